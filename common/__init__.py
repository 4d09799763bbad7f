"""What every package of ours shares, and that is no one package's job: the project's errors
(errors), the strict base of every file model (params), YAML files that place every error
at FILE:LINE:COLUMN (yamlfile), the float's hardware parameters that the float
configuration and the plant file both use (model_params), and the named tuples read by name
only that the records made every tick are (records).

Imports nothing of ours; profiler, hal and sim all import it.
"""
