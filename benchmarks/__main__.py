"""``python -m benchmarks`` (also ``pbr bench``): pbr against Mitsuba; see benchmarks/suite.py."""
from __future__ import annotations

import sys


def main(argv=None) -> int:
    from benchmarks.suite import main as suite_main
    return suite_main(argv)


if __name__ == "__main__":
    sys.exit(main())
