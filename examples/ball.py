"""A bouncing ball: a block of one's own, used by bouncing_ball.yaml through library:."""
from cosim.core.block import Block, Param, Reset


class BouncingBall(Block):
    type_name = "bouncing_ball"
    doc = "A ball falling from h0 (m), bouncing with restitution e. Outputs `h`, `v`."
    params = (Param("g", "float", default=9.81, unit="m/s2", doc="gravity"),
              Param("e", "float", default=0.8, doc="restitution"),
              Param("h0", "float", default=10.0, unit="m", doc="initial height"))

    def configure(self):
        self.add_output("h", 1, "m", depends_on=[])
        self.add_output("v", 1, "m/s", depends_on=[])
        self.initial_state = [self.p.h0, 0.0]
        self.add_zero_crossing("impact", direction="falling")

    def outputs(self, m, t, x, u):
        return [[x[0]], [x[1]]]

    def derivatives(self, m, t, x, u):
        return [x[1], -self.p.g]

    def zero_crossings(self, m, t, x, u):
        return [x[0]]

    def on_event(self, m, t, x, u, event):
        return Reset(x=[0.0, -self.p.e * x[1]])
