gatsbi_add_subdirs()
