"""The scene `arcsmm run` uses when no --scene is given: the demo scene fitted to a job.

A job names project IDs, a recipe, Viz steps and property config IDs; the demo scene has
realistic results but its own IDs. This copies the demo's results under the job's IDs, so a
bench run of any valid job meets a vision system that knows what it asks for.
"""
from __future__ import annotations

import copy
from importlib import resources

import yaml

from ..conformance.vision.scene import Scene, scene_from_document

DEMO_VISION_POINTS_PROJECT = 1      # scene_demo.yaml: box-locating (vision points, custom port)
DEMO_PATH_PROJECT = 2               # scene_demo.yaml: pallet-path (path planning, DO list)
PATH_KINDS = frozenset({"vision_path", "vision_plan"})


def demo_document() -> dict:
    text = resources.files("arcsmm.conformance.data").joinpath("scene_demo.yaml").read_text("utf-8")
    return yaml.safe_load(text)


def scene_for_job(spec) -> Scene:
    """The demo scene with the job's project / recipe / step / config IDs."""
    doc = demo_document()
    doc["name"] = f"demo-for-{spec.name}"
    doc["description"] = f"the demo scene's results under the IDs of job {spec.name}"
    if spec.vision is not None:
        source = DEMO_PATH_PROJECT if spec.kind in PATH_KINDS else DEMO_VISION_POINTS_PROJECT
        project = copy.deepcopy(doc["projects"][source])
        if spec.vision.recipe_id is not None:
            project["recipes"] = sorted(set(project.get("recipes", [])) | {spec.vision.recipe_id})
        if spec.vision.box_size_mm is not None:
            project["read_object_dimensions"] = True
        doc["projects"] = {spec.vision.project_id: project}
    if spec.viz is not None:
        viz = doc["viz"]
        if spec.viz.branch is not None:
            viz["branch_steps"] = {spec.viz.branch.step_id: max(spec.viz.branch.exit, 2)}
        if spec.viz.index is not None:
            viz["index_steps"] = {spec.viz.index.step_id: max(spec.viz.index.index, 2)}
        if spec.viz.set_properties or spec.viz.read_properties:
            # The job's own config IDs, on the demo's approach-speed parameter (step 4).
            lines = [f"write,{cid},4,speed,50" for cid in spec.viz.set_properties]
            lines += [f"read,{cid},4,speed" for cid in spec.viz.read_properties
                      if cid not in spec.viz.set_properties]
            viz["property_config"] = "\n".join(lines) + "\n"
    return scene_from_document(doc, f"scene for job {spec.name}", doc["name"])
