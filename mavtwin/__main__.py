import sys

from mavtwin.cli import main

sys.exit(main())
