"""Builds the optional compiled step kernel ``f3r_env._kernel`` (see ``f3r_env/kernel.py``).

Everything else about the package is in ``pyproject.toml``. Without a C compiler the build of the
extension fails softly (``optional=True``) and the env runs its Python kernel.
"""

import sys

from setuptools import Extension, setup

# No floating-point contraction (FMA): the C kernel rounds as the Python kernel it transcribes.
flags = [] if sys.platform == "win32" else ["-O2", "-ffp-contract=off"]
setup(ext_modules=[Extension("f3r_env._kernel", ["f3r_env/_kernel.c"], extra_compile_args=flags, optional=True)])
