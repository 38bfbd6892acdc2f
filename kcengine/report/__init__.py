"""The printed K&C report (PDF): :func:`report_test` takes what the report needs from each result,
:func:`write_report` writes the document (:mod:`.pdf`)."""

from .content import DrawnLine, DrawnPlot, MetricLine, ReportTest, compared_test, report_test
from .pdf import report_pages, write_report

__all__ = ["DrawnLine", "DrawnPlot", "MetricLine", "ReportTest", "compared_test", "report_pages", "report_test", "write_report"]
