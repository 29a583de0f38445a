"""Evaluation: one episode as a job with its metrics, seeded evaluations over local or Ray
backends, the result store, statistics, reports, plots and pictures. Imports sim.episode,
sim.recording and sim.render.
"""
