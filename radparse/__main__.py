"""``python -m radparse census FILE... [--json]``."""

import sys

from .census import main as census_main


def main() -> int:
    argv = sys.argv[1:]
    if not argv or argv[0] != "census":
        sys.stderr.write("usage: python -m radparse census FILE... [--json]\n")
        return 2
    return census_main(argv[1:])


if __name__ == "__main__":
    sys.exit(main())
