"""fincli: modal and dynamic finite-element analysis of composite monofins in water."""

__version__ = "0.1.0"
