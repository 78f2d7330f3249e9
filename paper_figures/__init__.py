"""The seed paper's ET-LF payload problem, figure by figure (``python -m paper_figures``)."""
