"""Grasps on the true meshes: sampling, adaptive closing, contacts, metrics and the design quality Q.

Modules: ``config`` (GraspConfig, all tolerances), ``metrics`` (gravity resistance, Ferrari-Canny),
``sdf`` (object signed-distance grid), ``sampling`` (seeded approach poses), ``closing`` (adaptive closing),
``contacts`` (contact points/normals/links), ``quality`` (Q per design and object).
Nothing heavy is imported here.
"""
