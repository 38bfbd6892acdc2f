"""Writing results back into the test-spec workbook: the flow, its plan, and the headless adapter.

The contract between the flow and the two workbook adapters is :mod:`kcengine.writeback.plan`.
"""
