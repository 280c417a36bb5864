"""Rendering HTML reports in headless Chromium for the tests (Debian's `chromium` package)."""

from __future__ import annotations

import base64
import json
import re
import shutil
import struct
import subprocess

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
SKIP_REASON = (
    "Debian's chromium is not installed (apt-get install -y chromium); "
    "the HTML report cannot be rendered"
)
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

_PROBE = """<script>
window.addEventListener('load', function () {
  var out = document.createElement('pre');
  out.id = 'hcobs-probe';
  out.textContent = JSON.stringify(Array.from(document.images).map(function (im) {
    return [im.complete, im.naturalWidth, im.naturalHeight];
  }));
  document.body.appendChild(out);
});
</script>
</body>"""


def png_size(data: bytes) -> tuple[int, int]:
    """(width, height) from a PNG's IHDR chunk."""
    assert data[:8] == PNG_SIGNATURE and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def embedded_png_sizes(text: str) -> list[tuple[int, int]]:
    """Sizes of the base64 PNG images embedded in an HTML page, in page order."""
    return [
        png_size(base64.b64decode(d))
        for d in re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', text)
    ]


def chromium(*args, tmp_path):
    return subprocess.run(
        [CHROMIUM, *CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / 'profile'}", *args],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def images_as_loaded(html_text: str, tmp_path) -> list[list]:
    """[complete, naturalWidth, naturalHeight] of every image once Chromium has loaded the page."""
    page = tmp_path / "probe.html"
    page.write_text(html_text.replace("</body>", _PROBE), encoding="utf-8")
    result = chromium("--virtual-time-budget=10000", "--dump-dom", page.as_uri(), tmp_path=tmp_path)
    match = re.search(r'<pre id="hcobs-probe">(.*?)</pre>', result.stdout, re.S)
    assert match, (
        f"chromium gave no probe output (exit {result.returncode}): {result.stderr[-500:]}"
    )
    return json.loads(match.group(1))
