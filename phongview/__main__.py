import sys

from phongview.app.cli import main

sys.exit(main())
