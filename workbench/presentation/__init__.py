"""Presentation: figures, the PDF report, the interactive tuner and the command line.
Nothing here computes an answer; it draws and writes what the rooms below return.
"""
