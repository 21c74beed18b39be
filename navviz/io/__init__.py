"""Importers: logged drives from ROS 1/2 bags, MCAP and KITTI raw become navviz sessions.

Every importer writes through the one ``SessionWriter`` (provenance kind ``import``) into a
temporary folder beside ``--out`` and renames it at the end, so a failed or interrupted
import leaves nothing at ``--out``.
"""
