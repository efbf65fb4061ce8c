import sys

from workbench.presentation.cli import main

if __name__ == "__main__":  # not again in a worker process (spawn and forkserver import __main__ anew)
    sys.exit(main())
