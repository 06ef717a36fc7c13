# hhv-trace: the story of an hhv-hil run from its CAN trace alone (summary, plots, decode, convert).
# python-can reads and writes the logs, cantools decodes them with can_dbc/hhv.dbc.
"""hhv-trace: analyse CAN traces of the hhv-hil hydraulic hybrid HIL bus."""

__version__ = "0.1.0"
