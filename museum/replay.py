"""``python -m museum.replay PATH.mcap [--save OUT.rrd]`` (or ``JOB_DIR --episode K``): watch an episode.

Builds a rerun recording from the stored MCAP log alone, at full rate. Without ``--save`` it spawns the
rerun viewer.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def resolve(path: Path, episode: int | None) -> Path:
    """The episode log named by a file, or by a job dir and an episode index."""
    if path.is_dir():
        if episode is None:
            raise ValueError(f"{path} is a job dir; name the episode with --episode K")
        from museum.files.layout import episode_path

        candidate = episode_path(path, episode)
        if not candidate.exists():
            found = (
                sorted(p.name for p in (path / "episodes").glob("ep_*.mcap"))
                if (path / "episodes").is_dir()
                else []
            )
            raise ValueError(
                f"{candidate} does not exist; this job dir has: {', '.join(found) or 'no episode logs'}"
            )
        return candidate
    if not path.exists():
        raise ValueError(f"{path} does not exist; give an episode log (.mcap) or a job dir with --episode K")
    return path


RRD_MAGIC = b"RRF"
"""how a rerun recording file begins (``RRF2`` today)"""


def check_save_path(save: Path, source: Path) -> None:
    """Refuse (ValueError) a --save path that would overwrite the log being replayed or any file that is
    not a rerun recording (an MCAP log, a user's file): museum overwrites only what it could have written."""
    if not save.exists():
        return
    if save.is_dir():
        raise ValueError(f"--save {save} is a directory; give a .rrd file path.")
    if save.resolve() == source.resolve():
        raise ValueError(f"--save {save} is the log being replayed; give another path for the .rrd file.")
    try:
        with open(save, "rb") as stream:
            head = stream.read(len(RRD_MAGIC))
    except OSError as err:
        raise ValueError(f"--save {save} cannot be read ({err.strerror}); give another path.") from err
    if head != RRD_MAGIC:
        raise ValueError(
            f"--save {save} exists and is not a rerun recording (.rrd); museum overwrites only a recording, "
            "never an episode log or another file: give a new path or remove it yourself."
        )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Replay an episode log in the rerun viewer.")
    ap.add_argument("path", type=Path, help="an episode log (.mcap) or a job dir")
    ap.add_argument("--episode", type=int, help="episode index, when PATH is a job dir")
    ap.add_argument("--save", type=Path, help="write a .rrd file instead of spawning the viewer")
    args = ap.parse_args(argv)
    from museum.logs.reader import LogError, read_episode
    from museum.logs.rerun_view import blueprint, build_recording, recording_for, save_rrd

    try:
        source = resolve(args.path, args.episode)
        if args.save:
            check_save_path(args.save, source)
        log = read_episode(source)
    except (ValueError, LogError) as err:
        print(f"museum.replay: {err}", file=sys.stderr)
        return 2
    if args.save:
        try:
            print(save_rrd(log, args.save))
        except OSError as err:
            from museum.files.atomic import os_error_text

            print(f"museum.replay: {os_error_text(err)}; give a writable --save path.", file=sys.stderr)
            return 1
        return 0
    rec = recording_for(log)
    rec.spawn(default_blueprint=blueprint(log))
    build_recording(log, rec)
    rec.flush()
    return 0


def cli() -> None:
    """Console-script entry point."""
    sys.exit(main())


if __name__ == "__main__":
    cli()
