import sys

from robojac.cli import main

sys.exit(main())
