"""slipctl: plural-wheel traction control by slip estimation (Chugo et al.).

The control law runs in the no_std Rust core; this package re-exports its
Python bindings (the private native module ``slipctl._slipctl``) and holds the
Python-side tools: the step-climbing simulator (``slipctl.sim``) and the
serial hardware runner (``slipctl.hw``).
"""

from slipctl._slipctl import __version__

__all__ = ["__version__"]
