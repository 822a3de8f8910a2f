"""The C toolchain, under its former name: it lives in ``cosim.core.toolchain`` (so that
cosim.output can compile its float formatter too); these are the same objects."""
from cosim.core.toolchain import (CFLAGS, COMPILES, compile_shared_library,  # noqa: F401
                                  find_c_compiler)

__all__ = ["CFLAGS", "COMPILES", "compile_shared_library", "find_c_compiler"]
