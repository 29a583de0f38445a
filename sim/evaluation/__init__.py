"""Evaluation: one episode as a job with its metrics, seeded evaluations over local or Ray
backends, the result store, statistics, reports and plots. Imports sim.episode and
picksim.sim.recording.recording.
"""
