"""Command line entry point (placeholder until subcommands land)."""
import sys


def main(argv=None) -> int:
    print("arcsmm 0.1.0")
    return 0


if __name__ == "__main__":
    sys.exit(main())
