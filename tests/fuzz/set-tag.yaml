segments: !!set {a, b}
