"""Pictures: the run figure (zones + speed profile), an animation, and the speed-limit field.

Needs the plot extra: pip install 'safety-filter[plot]'.
Run: python examples/05_pictures.py [OUTPUT_FOLDER]   (default ./safety-filter-out)
"""

import sys
from pathlib import Path

from safety_filter import Person, viz
from safety_filter.proxemics import ProxemicParams
from safety_filter.sim import run_scenario


def main(out: str = "safety-filter-out") -> None:
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    result = run_scenario("crossing", robot="go1", duration=9.0)
    viz.plot_run(result.log, folder / "crossing.png")
    viz.animate_run(result.log, folder / "crossing.gif", max_frames=20)
    walker = Person(id=1, position=(0.0, 0.0), velocity=(1.2, 0.0))  # [m], [m/s]
    viz.plot_speed_field(walker, ProxemicParams.paper("go1"), folder / "speed-field.png")
    print(f"wrote crossing.png, crossing.gif and speed-field.png in {folder}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
