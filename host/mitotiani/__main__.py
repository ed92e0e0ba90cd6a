"""`python -m mitotiani` runs the same command line as the `mitotiani` script."""
import sys

from mitotiani.cli.main import main

if __name__ == "__main__":  # importing the module (e.g. to list the package) runs nothing
    sys.exit(main())
