name: ÿşÃ(
