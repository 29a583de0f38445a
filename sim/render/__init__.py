"""Offscreen pictures of a world: a render-only copy of the compiled model with lights, a sky
and materials (the physics model is never changed), viewpoints placed from the scene, and PNG
grids. Imports sim's top-level modules (world, errors), scenes and robots only; it never steps
the simulation, it only poses a copy of the model from given joint positions.
"""
