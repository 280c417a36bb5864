import sys

from hcobs.cli import main

sys.exit(main())
