!!python/object:os.system {a: 1}
