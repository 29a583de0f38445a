"""Readers of external benchmark files: MotionBenchMaker UR5 problems (`mbm`) and Moving AI
grid maps and scenarios (`movingai`). Imports scenes only.
"""
