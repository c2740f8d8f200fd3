"""Sphinx configuration of the flagellum documentation site (``bash .ci/docs OUT``).

Sphinx with numpydoc and sphinx-gallery, the convention of NumPy, SciPy, scikit-image and
matplotlib: the package's 279 public definitions already carry numpydoc sections and
Sphinx roles, which this renders as they are written; the Markdown user guide and reports
are read by MyST; the CLI reference is generated from the commands themselves
(``write_cli_page``: typer 0.29 vendors its own click, which sphinx-click does not
recognise). Warnings are errors (``-W`` in ``.ci/docs``).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent

import flagellum  # noqa: E402

project = "flagellum"
author = "the flagellum developers"
copyright = "2026, the flagellum developers (MIT licence)"
version = release = flagellum.__version__

extensions = [
    "myst_parser",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "**/runs/**", "gallery_scripts/README.rst",
                    "gallery/*.ipynb", "gallery/*.py", "gallery/*.zip",
                    # a study's report in progress (issue 31), until it is in the toctree
                    "reports/map-convergence.md"]
suppress_warnings: list[str] = []

# the user guide's pages link to each other as files (they read on GitHub too)
myst_heading_anchors = 4
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]

# numpydoc: the docstrings' own sections; an undocumented or malformed docstring of the
# API pages is an error (the checks named here; docs/extending.md says how to write them)
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_validation_checks = {"GL03", "GL05", "GL06", "GL07", "PR02", "PR03", "PR06",
                              "RT02"}
autosummary_generate = True
templates_path = ["_templates"]
autodoc_typehints = "none"          # the numpydoc sections give the types, with units
autodoc_default_options = {"members": False}

# every reference in a docstring (:func:`...`, :class:`...`) must resolve
nitpicky = True
nitpick_ignore_regex = [
    (r"py:.*", r"(.*\.)?_[A-Za-z].*"),          # private names are not in the reference
    (r"py:.*", r"(np|numpy|xr|xarray|scipy|matplotlib|pathlib|os|typing|collections"
               r"|dask|pydantic|h5py|typer|datetime|concurrent|numba)(\..*)?"),
    (r"py:.*", r"(float|int|str|bool|dict|list|tuple|None|object|bytes|type|callable"
               r"|Path|Any|Sequence|Mapping|Iterable|Iterator|Callable|ndarray|Dataset"
               r"|DataArray|optional|array_like|array-like|default)"),
]

sphinx_gallery_conf = {
    "examples_dirs": "gallery_scripts",
    "gallery_dirs": "gallery",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "reset_modules": ("matplotlib",),
    "abort_on_example_error": True,
    "show_memory": False,
}

html_theme = "furo"
html_title = f"flagellum {release}"
html_static_path: list[str] = []
html_show_sourcelink = False

os.environ.setdefault("MPLBACKEND", "Agg")

# ---------------------------------------------------------------- the API reference
#: the packages of the API reference, in the order of the site, each with a one-line role
API_PACKAGES = {
    "flagellum.config": "Configuration (TOML sections as pydantic models)",
    "flagellum": "Top level: configure and simulate",
    "flagellum.problem": "The assembly layer: bodies, rod, fluid, driving, stepper",
    "flagellum.registry": "Registries of models and plug-ins",
    "flagellum.analysis": "Beat analysis and classification",
    "flagellum.store": "Run and track files",
    "flagellum.imaging": "Microscope video: render and track",
    "flagellum.sweep": "Parameter sweeps and phase maps",
    "flagellum.stability": "Linear (Floquet) stability of the planar beat",
    "flagellum.planar": "The planar model",
    "flagellum.units": "Physical units",
    "flagellum.viz": "Figures",
    "flagellum.validation": "Validation checks",
    "flagellum.hydro": "Hydrodynamic models",
    "flagellum.cosserat": "The Cosserat (sliding-controlled) flagellum",
    "flagellum.driving": "Driving laws",
    "flagellum.rod": "The discrete Kirchhoff rod",
    "flagellum.solver": "Implicit time stepping",
    "flagellum.forces": "External forces",
    "flagellum.pose": "Initial poses",
}


def _submodules(module) -> list[str]:
    """The public submodules of a package (for the top level: the plain modules)."""
    import pkgutil

    if not hasattr(module, "__path__"):
        return []
    found = []
    for info in pkgutil.iter_modules(module.__path__, module.__name__ + "."):
        leaf = info.name.rsplit(".", 1)[-1]
        if leaf.startswith("_") or leaf in {"examples", "cli"}:
            continue
        if module.__name__ == "flagellum" and (info.ispkg or info.name in API_PACKAGES):
            continue
        found.append(info.name)
    return sorted(found)


def write_api_pages() -> None:
    """Write ``api/<package>.rst`` for every package above, listing its ``__all__``.

    The pages are generated at every build (``api/*.rst`` is not committed), so a name
    added to a package's ``__all__`` appears in the reference without editing the site.
    """
    import importlib

    api = DOCS / "api"
    api.mkdir(exist_ok=True)
    documented: dict[int, str] = {}     # id of an object -> the page that documents it
    for name, role in API_PACKAGES.items():
        module = importlib.import_module(name)
        names = [n for n in getattr(module, "__all__", [])
                 if not n.startswith("_") and n != "__version__"]
        public, data, elsewhere = [], [], []
        for n in names:
            obj = getattr(module, n)
            if not callable(obj):
                data.append(n)
            elif id(obj) in documented:
                elsewhere.append(f":obj:`{n} <{documented[id(obj)]}.{n}>`")
            else:
                documented[id(obj)] = name
                public.append(n)
        title = f"``{name}``: {role}"
        lines = [title, "=" * len(title), "", f".. automodule:: {name}", "   :no-members:",
                 "", f".. currentmodule:: {name}", ""]
        if public:
            lines += [".. autosummary::", "   :toctree: generated", "   :nosignatures:", ""]
            lines += [f"   {n}" for n in sorted(public, key=str.lower)] + [""]
        if elsewhere:
            lines += ["Also here, documented with the package above: "
                      + ", ".join(elsewhere) + ".", ""]
        if data:
            lines += ["Constants", "---------", ""]
            for n in data:
                lines += [f".. autodata:: {n}", "   :no-value:", ""]
        modules = _submodules(module)
        if modules:
            lines += ["Modules", "-------", ""]
            for sub in modules:
                lines += [f".. automodule:: {sub}", "   :no-members:"]
                if sub.rsplit(".", 1)[-1] in names:     # a module named as one of its names
                    lines += ["   :no-index:"]
                lines += [""]
        text = "\n".join(lines)
        page = api / f"{name}.rst"
        if not page.exists() or page.read_text() != text:
            page.write_text(text)
    index = ["API reference", "=============", "",
             "Every public name of the package, by package, generated from the docstrings.",
             "", ".. toctree::", "   :maxdepth: 1", ""]
    index += [f"   {name}" for name in API_PACKAGES]
    text = "\n".join(index) + "\n"
    if not (api / "index.rst").exists() or (api / "index.rst").read_text() != text:
        (api / "index.rst").write_text(text)


def _cli_help(text: str | None) -> list[str]:
    import inspect

    return inspect.cleandoc(text or "").replace("\b\n", "").splitlines()


def write_cli_page() -> None:
    """Write ``api/cli.rst``: every ``flagellum`` command, its arguments and options.

    Generated from the commands themselves (the typer app's click objects), so that it
    is what ``flagellum COMMAND --help`` prints, at every build.
    """
    import typer.main

    from flagellum.cli import app as cli_app

    group = typer.main.get_command(cli_app)
    lines = ["Command-line reference", "======================", "",
             "Generated from the commands themselves: ``flagellum COMMAND --help`` prints "
             "the same. Every command exits with one of the "
             ":ref:`exit codes <exit-codes>`.", "",
             ".. program:: flagellum", "",
             ".. option:: --version", "", "   Print the version and exit.", ""]
    for name in sorted(group.commands):
        command = group.commands[name]
        args = " ".join(p.name.upper() for p in command.params
                        if type(p).__name__.endswith("Argument"))
        title = f"flagellum {name}"
        lines += [title, "-" * len(title), "", ".. code-block:: text", "",
                  f"   flagellum {name} [OPTIONS] {args}".rstrip(), ""]
        lines += _cli_help(command.help) + ["", f".. program:: flagellum {name}", ""]
        for param in command.params:
            if type(param).__name__.endswith("Argument"):
                spec = param.name.upper()
            else:
                flags = [*param.opts, *getattr(param, "secondary_opts", [])]
                metavar = "" if getattr(param, "is_flag", False) else " <value>"
                spec = ", ".join(f"{flag}{metavar}" for flag in flags)
            help_text = " ".join(_cli_help(getattr(param, "help", None))) or "(no help)"
            default = param.default
            extra = ""
            if param.required:
                extra = " Required."
            elif default not in (None, False, "") and not callable(default):
                extra = f" Default: ``{default}``."
            lines += [f".. option:: {spec}", "", f"   {help_text}{extra}", ""]
    text = "\n".join(lines)
    page = DOCS / "api" / "cli.rst"
    if not page.exists() or page.read_text() != text:
        page.write_text(text)


write_api_pages()
write_cli_page()


# ------------------------------------------------- references to what is not in the reference
def _attribute(obj, attr: str):
    """``obj.attr``, or a field or instance attribute (``self.attr = ...``) of a class."""
    import inspect

    if hasattr(obj, attr):
        return getattr(obj, attr)
    fields = getattr(obj, "model_fields", None) or getattr(obj, "__dataclass_fields__", None)
    if fields and attr in fields:
        return fields[attr]
    if inspect.isclass(obj):
        try:
            if f"self.{attr} =" in inspect.getsource(obj) or f"self.{attr}:" in \
                    inspect.getsource(obj):
                return attr
        except (OSError, TypeError):
            pass
    raise AttributeError(attr)


def _exists(target: str, module: str | None, cls: str | None) -> bool:
    """Whether ``target`` names a module, class, function or attribute of the code."""
    import importlib

    candidates = [target]
    if module:
        candidates += [f"{module}.{target}"]
        if cls:
            candidates += [f"{module}.{cls}.{target}"]
    for name in candidates:
        parts = name.rstrip(".").split(".")
        for cut in range(len(parts), 0, -1):
            try:
                obj = importlib.import_module(".".join(parts[:cut]))
            except Exception:
                continue
            try:
                for attr in parts[cut:]:
                    obj = _attribute(obj, attr)
            except (AttributeError, KeyError):
                break
            return True
    return False


def _missing_reference(app, env, node, contnode):
    """Resolve a docstring's reference that Sphinx could not, or let it warn.

    A short name documented once in the reference (``beat_report`` for
    ``flagellum.analysis.beat_report``) links there; a name that exists in the code but
    is not part of the public reference (a module's helper) is shown as code, unlinked;
    a name that exists nowhere (a typo, a renamed function) stays a warning, which
    ``-W`` makes an error.
    """
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"].lstrip("~.")
    domain = env.get_domain("py")
    matches = [name for name in domain.objects
               if name == target or name.endswith("." + target)]
    if len(matches) == 1:
        return domain.resolve_xref(env, node["refdoc"], app.builder, node["reftype"],
                                   matches[0], node, contnode)
    if _exists(target, node.get("py:module"), node.get("py:class")):
        return contnode
    # ``Class.member`` or ``NAME`` of a module that imports it: the first name is documented
    # or defined in one of the package's modules, and has the rest
    first, _, rest = target.partition(".")
    owners = [name for name in domain.objects if name.endswith("." + first)]
    owners += [f"{mod}.{first}" for mod, m in list(sys.modules.items())
               if mod.startswith("flagellum") and hasattr(m, first)]
    if any(_exists(f"{owner}.{rest}" if rest else owner, None, None) for owner in owners):
        return contnode
    return None


def setup(app):
    app.connect("missing-reference", _missing_reference)
