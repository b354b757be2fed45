import sys

from limenv.cli import main

sys.exit(main())
