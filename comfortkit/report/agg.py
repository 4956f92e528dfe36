"""pyplot on matplotlib's Agg backend, for the report's modules that draw with it: the backend is chosen here once,
before pyplot loads, whatever display the machine has."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

__all__ = ["plt"]
