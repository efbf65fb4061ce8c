import sys

from workbench.presentation.cli import main

sys.exit(main())
