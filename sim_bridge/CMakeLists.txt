toro_add_subdirs()
