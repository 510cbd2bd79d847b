import sys

from pushpull.cli.main import main

sys.exit(main())
