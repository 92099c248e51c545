# SITL: the world library (world/) and, beside it, the lockstep runner. Each child registers itself.
gatsbi_add_subdirs()
