"""Rerun recordings: the episode recorder, its geometry, and the reader that loads a `.rrd`
back. Imports sim.world only.
"""
