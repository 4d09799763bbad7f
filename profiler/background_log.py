"""Compatibility: the background log is profiler.log.background (import it from profiler.log)."""
from profiler.log.background import BackgroundLog, LogError, open_log

__all__ = ["BackgroundLog", "LogError", "open_log"]
