name: !!python/name:os.system
segments: []
