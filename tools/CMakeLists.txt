add_subdirectory(argonaut)
