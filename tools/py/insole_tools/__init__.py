"""insole_tools: the Python tools of the insole project, one package, one entry point.

    python -m insole_tools VERB [ARGS...]      (tools/py/run VERB puts the package on PYTHONPATH)
    python -m insole_tools --help              the verbs

Every verb takes --help. The shared grammar (the same as the `insole` commands): -o names the
primary output, --truth names a truth file, old spellings are accepted for one release with a
one-line deprecation warning on stderr. Every CSV a tool reads goes through insole_tools.csvio.
"""

# verb -> (module, one-line summary). The wrappers in tools/ (plots, score, import, ...) run these.
VERBS = {
    'plots': ('plots', 'paper-style figures of the magnetic heading comparison (PNG)'),
    'score': ('score', 'score a replay trajectory against a real data set\'s truth (JSON)'),
    'import': ('importer', 'import a foot-mounted IMU recording into the canonical LCM log'),
    'monitor': ('monitor', "the commander's view of an insole LCM bus (every wearer, alerts), a mission replay, or a headless PNG + summary"),
    'gait-stats': ('gait_stats', 'gait statistics of the simulated walk against the real trials'),
    'faults': ('faults', 'the fault matrix: simulate, replay, eval one row per fault'),
    'mag-compare-table': ('mag_compare', 'the table of a tools/mag-compare output directory'),
    'field-stats': ('field_stats', 'how quasi-static the field of a walk was (detector CSV)'),
    'heading-floor': ('heading_floor', 'how much of the landmark error is heading, how much step length'),
    'mag-heading-error': ('mag_heading_error', 'per-stance magnetic heading against the truth'),
    'demo-methods': ('demo_methods', 'the demo\'s figure and metrics table of every heading method'),
    'demo-report': ('demo_report', 'the quick demo\'s score and plot of one trajectory'),
    'stance-realism': ('stance_realism', 'how still the simulated stances are against the real feet (fit, check)'),
    'stance-cv': ('stance_cv', 'stance detection across gaits: evaluate, and fit the defaults by cross-validation'),
    'export': ('export', 'pose tracks of an LCM log as GeoJSON and Foxglove MCAP (insole export)'),
    'doc-commands': ('doc_commands', 'the README\'s command table from insole --help (--write / --check)'),
    'mag-iron': ('mag_iron', 'the shoe\'s magnetometer iron from the gyro over strides, and how constant the field is'),
    'step-rise': ('step_rise', 'a level walk\'s rise per step, and what gyro timing and sensor scale do to it'),
}
