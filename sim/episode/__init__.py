"""One episode in MuJoCo: the executor and its monitors (contacts, stems), sway, suction welds,
guarded motions and the pick sequence with its per-fruit outcome; the hold episode. Imports
picksim.sim.recording.recording and the top-level sim modules.
"""
