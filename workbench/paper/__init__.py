"""The checks of the seed paper: its verification tables and figures (Tables 1-2,
Fig. 5) and the Section 5 parameter studies.
"""
