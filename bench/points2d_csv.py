"""Reading a points2d.csv (DeepFly3D's detections or `df3d synth`'s truth) for the bench scripts."""
import csv


def rows(path, visible_only):
    """Yields (frame, camera, joint, x, y) per row; with visible_only, skips rows marked visible=0
    (the synthetic truth's hidden joints; the sample has no such column)."""
    with open(path) as f:
        for row in csv.DictReader(f):
            if visible_only and row.get("visible") == "0":
                continue
            yield int(row["frame"]), int(row["camera"]), row["joint"], float(row["x"]), float(row["y"])
