"""The session report (PDF), Qt-free: matplotlib's object-oriented API only, never pyplot."""
from .build import build_report

__all__ = ["build_report"]
