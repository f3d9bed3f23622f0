"""Write the object and pusher meshes + marker textures of a scenario to a directory.

The scene generates these files on demand in its cache (see ``pushviz_drake/scene/mesh_cache.py``);
this script copies them out, e.g. to inspect them in a mesh viewer or to print the markers.

Example::

    python tools/make_textures.py examples/khepera_fig12.yaml --out /tmp/pushviz-models
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from pushviz_drake.scenario import Scenario
from pushviz_drake.scenario_io import load_scenario
from pushviz_drake.scene.object_model import object_mesh_path
from pushviz_drake.scene.pusher import pusher_plate_mesh_path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", help="scenario YAML (default: built-in defaults)")
    parser.add_argument("--out", required=True, type=Path, help="output directory")
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario) if args.scenario else Scenario()
    args.out.mkdir(parents=True, exist_ok=True)
    paths = [object_mesh_path(scenario.object)]
    paths += [pusher_plate_mesh_path(scenario.pushers, i) for i in (0, 1)]
    for obj in paths:
        for f in obj.parent.iterdir():
            shutil.copy2(f, args.out / f.name)
            print(args.out / f.name)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
