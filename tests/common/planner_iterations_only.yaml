# Planner settings for tests whose results must not depend on the machine's load: only the
# iteration budget may end a query. The default wall-clock guard (5 s) is reached by the hardest
# queries in a sanitizer build on a loaded machine, and then a run fails (or a verdict changes)
# because of the load, not the code.
max_time_s: 600.0
