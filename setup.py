"""Build hook for the compiled kernels (rainflow, load model, classified-log records); all
metadata is in pyproject.toml.

The extension is optional: where no C compiler is available the package still
installs and ``onboard.durability`` falls back to its pure-Python kernel,
which gives identical results, only slower (``onboard.durability.KERNEL``
says which one is in use).
"""

import sys

from setuptools import Extension, setup

# No fused multiply-add: the kernel must round exactly like the pure-Python
# twin and numpy, which the tests check bit for bit.
_STRICT_FP = ["/fp:precise"] if sys.platform == "win32" else ["-ffp-contract=off"]

setup(
    ext_modules=[
        Extension(
            "onboard.durability._fourpoint",
            sources=["onboard/durability/_fourpoint.c"],
            extra_compile_args=_STRICT_FP,
            optional=True,
        ),
        Extension(
            "onboard._records",
            sources=["onboard/_records.c"],
            optional=True,
        ),
        Extension(
            "replay.loads._halfcar",
            sources=["replay/loads/_halfcar.c"],
            extra_compile_args=_STRICT_FP,
            optional=True,
        ),
    ]
)
