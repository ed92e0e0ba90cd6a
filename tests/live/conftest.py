import pathlib
import sys

here = pathlib.Path(__file__).parent
sys.path.insert(0, str(here))     # livecases: short simulated runs watched live
