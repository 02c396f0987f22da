"""The unit square as the tests' field snapshots use it: n × n squares, each cut into two
triangles along its diagonal from (i, j) to (i + 1, j + 1)."""


def unit_square(n):
    """(points [(x, y)], triangles [(a, b, c)]), points numbered row by row from (0, 0)."""
    pts = [(i / n, j / n) for j in range(n + 1) for i in range(n + 1)]
    v = lambda i, j: j * (n + 1) + i
    tris = []
    for j in range(n):
        for i in range(n):
            tris += [(v(i, j), v(i + 1, j), v(i + 1, j + 1)), (v(i, j), v(i + 1, j + 1), v(i, j + 1))]
    return pts, tris
