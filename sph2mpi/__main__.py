"""Command line: ``python -m sph2mpi [--version]``.

Running a case file arrives with the ISPH solver (issue 3); this entry point already exists so the
console script ``sph2mpi`` is installed and stable.
"""

import argparse
import sys

from . import __version__
from .runtime import tune_malloc


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="sph2mpi",
        description="MPI-parallel ISPH solver with SPH(2) operators and vertical coordinate transforms.")
    parser.add_argument("--version", action="version", version=f"sph2mpi {__version__}")
    parser.parse_args(argv)
    tune_malloc()
    parser.print_help()
    return 0


if __name__ == "__main__":
    sys.exit(main())
