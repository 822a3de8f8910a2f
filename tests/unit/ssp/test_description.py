"""How SSP connectors become ports (cosim.ssp.description), without FMUs."""
from __future__ import annotations

from cosim.ssp.description import port_name, vector_groups


def test_elements_zero_to_n_minus_one_make_a_vector_port_in_element_order():
    assert vector_groups(["a.y[1]", "a.y[0]", "b", "c.u[0]", "c.u[2]", "d[0]"]) == [
        ("a.y", ["a.y[0]", "a.y[1]"]), ("b", ["b"]), ("c.u[0]", ["c.u[0]"]),
        ("c.u[2]", ["c.u[2]"]), ("d", ["d[0]"])]


def test_a_name_that_is_also_a_base_keeps_its_elements_apart():
    assert vector_groups(["x", "x[0]", "x[1]"]) == [("x", ["x"]), ("x[0]", ["x[0]"]),
                                                   ("x[1]", ["x[1]"])]


def test_port_names_are_identifiers_and_unique():
    taken: set[str] = set()
    assert [port_name(n, taken) for n in ["lag.y", "lag_y", "3d", "der(x)", ""]] == [
        "lag_y", "lag_y_2", "_3d", "der_x", "port"]
