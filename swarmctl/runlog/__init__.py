"""Run records: the JSON Lines log written as a run goes (`writer`), the records it holds
(`records`: headers, rounds, samples, summaries), and the reader that turns a log back into a
typed run for the report and the doors (`reader`)."""

from .writer import RunLog, read_log

__all__ = ["RunLog", "read_log"]
