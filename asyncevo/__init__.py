"""asyncevo: synchrony in joint robot body + controller evolution, on a virtual cluster."""

__version__ = "0.1.0"

__all__ = ["__version__"]
