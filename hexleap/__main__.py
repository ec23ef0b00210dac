import sys

from hexleap.cli import main

sys.exit(main())
