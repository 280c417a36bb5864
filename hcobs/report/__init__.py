"""Reports: builders that return plain data, and renderers (text, Markdown, JSON).

Builders (:mod:`hcobs.report.design`) compute; renderers (:mod:`hcobs.report.render`)
only format. The JSON form of a report is the builder's data itself, a stable
contract documented in ``docs/json.md``.
"""
