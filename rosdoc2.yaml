## rosdoc2 configuration of qlattice_planner (package.xml: <export><rosdoc2>).
## The documentation is a Sphinx project in docs/source (MyST Markdown pages, the Python API
## from the docstrings); its conf.py sets everything, so rosdoc2 only runs it.
type: 'rosdoc2 config'
version: 1

---

settings:
    generate_package_index: false
    always_run_doxygen: false
    enable_breathe: false
    enable_exhale: false
    always_run_sphinx_apidoc: false

builders:
    - sphinx: {
        name: 'qlattice_planner',
        sphinx_sourcedir: 'docs/source',
        output_dir: ''
    }
