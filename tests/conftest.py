import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import pbr  # noqa: E402,F401  (configures libLLVM before anything imports drjit)
