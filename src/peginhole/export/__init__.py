"""Exports of project artefacts to other tools' formats (LeRobot datasets)."""
