name: x
segments: &a [*a]
