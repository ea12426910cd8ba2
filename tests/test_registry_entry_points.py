"""The registry's own reading of entry points (aa_framework.registry.entry_points) against
importlib.metadata's, on this interpreter's path and on distributions written here: the
same entry points, distributions and versions, the first distribution of a name winning."""

from __future__ import annotations

import os
import subprocess
import sys
from importlib import metadata
from pathlib import Path

from aa_framework.registry import entry_points


def theirs(path: list[str] | None = None) -> list[tuple]:
    """What importlib.metadata.entry_points(group=G) gives, for every group, with ``path``
    as sys.path (its default)."""
    saved = sys.path[:]
    if path is not None:
        sys.path[:] = path
    try:
        groups = {ep.group for dist in metadata.distributions() for ep in dist.entry_points}
        return sorted((ep.group, ep.name, ep.value, ep.dist.name, ep.dist.version)
                      for group in groups for ep in metadata.entry_points(group=group))
    finally:
        sys.path[:] = saved


def mine(path: list[str] | None = None, group: str | None = None) -> list[tuple]:
    return sorted((e.group, e.name, e.value, e.dist_name, e.dist_version) for e in entry_points(group, path))


def test_the_same_entry_points_as_importlib_metadata_on_this_path():
    assert mine() == theirs()
    groups = {g for g, *_ in mine()}
    assert "aa_framework" in groups and "console_scripts" in groups
    assert mine(group="aa_framework") == [t for t in theirs() if t[0] == "aa_framework"]
    assert sorted(t[1] for t in mine(group="aa_framework")) == sorted(
        ep.name for ep in metadata.entry_points(group="aa_framework"))


def dist_info(folder: Path, name: str, version: str, entry_points: str | None, suffix: str = "dist-info",
              stem: str | None = None, meta: str = "METADATA") -> None:
    stem = stem or name.replace("-", "_") + "-" + version  # as pip names the folder
    d = folder / f"{stem}.{suffix}"
    d.mkdir(parents=True)
    (d / meta).write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n\nA description: here.\n")
    if entry_points is not None:
        (d / "entry_points.txt").write_text(entry_points)


def test_the_same_on_distributions_written_here(tmp_path):
    first, second = tmp_path / "first", tmp_path / "second"
    eps = "# a comment\n[aa_framework]\nhello = aa_hello.plugin\n\n[console_scripts]\nhello = aa_hello.cli:main.run\n"
    dist_info(first, "aa-hello", "1.2", eps)
    dist_info(second, "aa_Hello", "9.0", "[aa_framework]\nshadowed = aa_hello_old\n")  # the same name, later: not seen
    dist_info(second, "aa-other", "0.3", "[aa_framework]\nother=aa_other:plugin\n", suffix="egg-info",
              stem="aa_other", meta="PKG-INFO")  # a develop install: no version in the folder's name
    dist_info(second, "no-entry-points", "1.0", None)
    (second / "not-a-dist.txt").write_text("x")
    path = [str(first), str(second), str(tmp_path / "missing")]
    assert mine(path) == theirs(path)
    assert mine(path, "aa_framework") == [
        ("aa_framework", "hello", "aa_hello.plugin", "aa-hello", "1.2"),
        ("aa_framework", "other", "aa_other:plugin", "aa-other", "0.3"),
    ]


def test_an_entry_point_loads_its_module_and_attribute(tmp_path):
    (tmp_path / "aa_probe_mod.py").write_text("class Outer:\n    class Inner:\n        pass\n")
    dist_info(tmp_path, "aa-probe", "1.0", "[aa_framework]\nprobe = aa_probe_mod:Outer.Inner\n")
    sys.path.insert(0, str(tmp_path))
    try:
        (ep,) = entry_points("aa_framework", [str(tmp_path)])
        assert ep.load().__qualname__ == "Outer.Inner"
    finally:
        sys.path.remove(str(tmp_path))
        sys.modules.pop("aa_probe_mod", None)


def test_loading_the_registry_tells_pydantic_there_are_no_pydantic_plugins_unless_told_otherwise():
    code = ("import os, sys\nfrom aa_framework.registry import registry\nr = registry()\n"
            "print(os.environ.get('PYDANTIC_DISABLE_PLUGINS'), len(r.all()) > 5, r.broken)\n")
    env = {k: v for k, v in os.environ.items() if k != "PYDANTIC_DISABLE_PLUGINS"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert out.stdout.split() == ["__all__", "True", "[]"], out.stderr
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env={**env, "PYDANTIC_DISABLE_PLUGINS": "someplugin"})
    assert out.stdout.split() == ["someplugin", "True", "[]"], out.stderr


def test_a_zip_archive_on_the_path_is_read_by_importlib_metadata(tmp_path):
    import zipfile

    archive = tmp_path / "plugins.zip"
    with zipfile.ZipFile(archive, "w") as z:
        z.writestr("aa_zipped-2.0.dist-info/METADATA", "Metadata-Version: 2.1\nName: aa-zipped\nVersion: 2.0\n")
        z.writestr("aa_zipped-2.0.dist-info/entry_points.txt", "[aa_framework]\nzipped = aa_zipped\n")
    folder = tmp_path / "folder"
    dist_info(folder, "aa-plain", "1.0", "[aa_framework]\nplain = aa_plain\n")
    path = [str(archive), str(folder)]
    assert mine(path) == theirs(path)
    assert [t[1] for t in mine(path, "aa_framework")] == ["plain", "zipped"]
