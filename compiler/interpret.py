"""The reference interpreter: one step of a task, walking the typed IR in Python.

Slow and plain on purpose: compiled kernels are tested against it. Random draws
come from ``u``, a sequence of uniform numbers in [0, 1) consumed in program order
(effects, then settle rules, then observation noise), so both back ends given the
same numbers make the same choices.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from . import ir
from .evaluate import Env, EvalError, bindings, evaluate, source_values
from .layout import GOAL, HORIZON, RISK, RUNNING, Layout, build_layout
from .observations import Alphabet, build_alphabet, oracle_channel


class ModelFault(EvalError):
    """The task did something its declarations forbid (a value outside its domain)."""


PROBABILITY_FAULT = "a probability outside 0..1"


def probability(e, env) -> float:
    """The value of a probability expression; outside 0..1 (or NaN) it is a fault."""
    p = float(evaluate(e, env))
    if not 0.0 <= p <= 1.0:
        raise ModelFault(f"{PROBABILITY_FAULT} ({p:g})", getattr(e, "span", None))
    return p


@dataclass
class StepResult:
    state: list[int]
    obs: int
    reward: float
    status: int


class Draws:
    """Random choices of one step, each made from one uniform number of ``u``."""

    def __init__(self, u):
        self.u, self.i = u, 0

    def choose(self, probs: list[float]) -> int:
        if self.i >= len(self.u):
            raise ModelFault("the step needs more random numbers than were given")
        x = float(self.u[self.i])
        self.i += 1
        return pick(probs, x)


class Enumeration(Draws):
    """Follows a script of choices instead of sampling, to enumerate every outcome.

    ``script`` fixes the first choices; later ones take branch 0 and are recorded, so a
    depth-first walk over scripts visits each outcome once with its probability.
    """

    def __init__(self, script: tuple[int, ...]):
        self.script, self.made, self.prob = script, [], 1.0

    def choose(self, probs: list[float]) -> int:
        k = len(self.made)
        i = self.script[k] if k < len(self.script) else 0
        self.made.append((i, len(probs)))
        self.prob *= probs[i]
        return i


def noisy(true: int, n: int, accuracy: float) -> list[float]:
    """Right with probability ``accuracy``, else one of the other n-1 values uniformly."""
    if n == 1:
        return [1.0]
    wrong = (1.0 - accuracy) / (n - 1)
    return [accuracy if i == true else wrong for i in range(n)]


def is_noisy(c: ir.Channel, oracle=None) -> bool:
    """Whether a channel's value is drawn (one uniform) rather than computed.

    An accuracy or reliability that folds to the constant 1 is no noise at all: such a
    channel draws nothing, so a task with a truthful user stays deterministic.
    """
    if c.distribution is not None:
        return True
    prob = c.accuracy if c.accuracy is not None else (
        oracle.reliability if oracle is not None else None)
    return prob is not None and not (isinstance(prob, ir.Const) and prob.value == 1.0)


def pick(probs: list[float], u: float) -> int:
    """Index drawn by cumulative probabilities; the last one takes rounding slack."""
    acc = 0.0
    for i, p in enumerate(probs):
        acc += p
        if u < acc:
            return i
    return len(probs) - 1


class Interpreter:
    def __init__(self, task: ir.TaskIR):
        self.task = task
        self.layout: Layout = build_layout(task)
        self.alphabet: Alphabet = build_alphabet(task)
        self._statics = {o.index: o.values for o in task.objects}
        self._by_type = {t: [o.index for o in task.objects if o.type_name == t]
                         for t in task.types}

    # ------------------------------------------------------------ environments

    def env(self, state, pre=None) -> Env:
        lay = self.layout
        read = lambda s: (lambda o, p: s[lay.slot(o, p)])          # noqa: E731
        pre = pre if pre is not None else state
        return Env(lambda o, p: self._statics[o][p], self._by_type.__getitem__,
                   self.task.derived, read(state), read(pre), state[lay.t], pre[lay.t])

    def bind_args(self, env: Env, action: ir.GroundAction) -> Env:
        schema = self.task.actions[action.schema]
        for (var, _), value in zip(schema.params, action.args):
            env = env.bind(var, value)
        return env

    # ------------------------------------------------------------ interface

    def legal(self, s, a: int) -> bool:
        action = self.task.ground_actions[a]
        schema = self.task.actions[action.schema]
        if s[self.layout.status] != RUNNING:
            return False
        if schema.oracle is not None and s[self.layout.questions] <= 0:
            return False
        if schema.when is None:
            return True
        return bool(evaluate(schema.when, self.bind_args(self.env(s), action)))

    def constraint(self, s, t: int | None = None) -> bool:
        t = s[self.layout.t] if t is None else t
        terminal = s[self.layout.status] != RUNNING
        env = self.env(s)
        env.t = t
        for c in self.task.constraints:
            applies = (c.scope == "always" or (c.scope == "end" and terminal) or
                       (c.scope == "window" and c.window[0] <= t <= c.window[1]))
            if applies and not evaluate(c.expr, env):
                return False
        return True

    def starts(self, s) -> bool:
        """Whether s meets every start condition (True when the task has none); a
        condition that faults there is not met, as in the kernels."""
        env = self.env(s)
        try:
            return all(bool(evaluate(c, env)) for c in self.task.start)
        except EvalError:
            return False

    def property_value(self, s, pre, k: int) -> bool:
        """The value of property k's formula in s, pre() reading pre."""
        return bool(evaluate(self.task.properties[k].expr, self.env(s, pre)))

    def after_value(self, pre, a: int, s, o: int, k: int) -> bool:
        """Whether the step pre --a--> s, observing o, keeps `after` property k (True
        for steps of other actions, and when a channel it reads gave no answer)."""
        prop, action = self.task.properties[k], self.task.ground_actions[a]
        if action.schema != prop.action:
            return True
        env = self.bind_args(self.env(s, pre), action)
        if prop.observed:
            sig = self.alphabet.signature_of(action.schema)
            for var, chan, i in zip(prop.observed, sig.channels, sig.decode(o)):
                if var is None:
                    continue
                if i >= len(chan.values):
                    return True
                env = env.bind(var, chan.values[i])
        return bool(evaluate(prop.expr, env))

    def step(self, s, a: int, u) -> StepResult:
        action = self.task.ground_actions[a]
        schema = self.task.actions[action.schema]
        draws, cur = Draws(u), list(s)
        env = lambda: self.bind_args(self.env(cur, s), action)    # noqa: E731
        self.run(schema.effects, env, cur, s, draws, action)
        self.settle(schema.name, cur, s, draws)
        cur[self.layout.t] = s[self.layout.t] + 1
        if schema.oracle is not None:
            cur[self.layout.questions] = s[self.layout.questions] - 1
        obs = self.observe(schema, action, cur, s, draws)
        reward, status = self.outcome(schema, action, cur, s)
        cur[self.layout.status] = status
        return StepResult(cur, obs, reward, status)

    # ------------------------------------------------------------ effects

    def run(self, stmts, env_of, cur, pre, draws, action, extra=None):
        for st in stmts:
            self.exec(st, env_of, cur, pre, draws, action, extra or {})

    def exec(self, st, env_of, cur, pre, draws, action, extra):
        env = env_of()
        for var, value in extra.items():
            env = env.bind(var, value)
        if isinstance(st, ir.Assign):
            self.write(st.target, evaluate(st.value, env), env, cur, st)
        elif isinstance(st, ir.Resample):
            self.resample(st, env, cur, draws)
        elif isinstance(st, ir.If):
            body = st.then if evaluate(st.cond, env) else st.other
            self.run(body, env_of, cur, pre, draws, action, extra)
        elif isinstance(st, ir.OneOf):
            probs = [probability(p, env) for p, _ in st.branches]
            body = st.branches[draws.choose(probs)][1]
            self.run(body, env_of, cur, pre, draws, action, extra)
        elif isinstance(st, ir.Every):
            for value in source_values(st.source, env):
                inner = {**extra, st.var: value}
                e = env_of()
                for var, v in inner.items():
                    e = e.bind(var, v)
                if st.cond is None or evaluate(st.cond, e):
                    self.run(st.body, env_of, cur, pre, draws, action, inner)
        else:
            raise TypeError(f"no rule for statement {type(st).__name__}")

    def write(self, target: ir.Prop, value, env, cur, st):
        obj = evaluate(target.obj, env)
        lo, hi = self.task.objects[obj].domains[target.prop]
        v = int(value)
        if not lo <= v <= hi:
            name = self.task.objects[obj].name
            raise ModelFault(f"{name}.{target.prop} = {v} is outside its domain {lo}..{hi}",
                             st.span)
        cur[self.layout.slot(obj, target.prop)] = v

    def resample(self, st: ir.Resample, env, cur, draws):
        obj = evaluate(st.target.obj, env)
        if st.dist is None:
            lo, hi = self.task.objects[obj].domains[st.target.prop]
            n = hi - lo + 1
            value = lo + draws.choose([1.0 / n] * n)
        else:
            probs = [probability(p, env) for _, p in st.dist]
            value = st.dist[draws.choose(probs)][0]
        self.write(st.target, value, env, cur, st)

    def settle(self, schema_name, cur, pre, draws):
        rules = [r for r in self.task.settle if r.after is None or schema_name in r.after]
        for _ in range(self.task.settle_rounds):
            fired = False
            for rule in rules:
                if self.fire(rule, cur, pre, draws):
                    fired = True
                    if rule.stop:
                        return
            if not fired:
                return

    def fire(self, rule: ir.SettleRule, cur, pre, draws) -> bool:
        env_of = lambda: self.env(cur, pre)                       # noqa: E731
        if rule.loop is None:
            if not evaluate(rule.when, env_of()):
                return False
            self.run(rule.effects, env_of, cur, pre, draws, None)
            return True
        var, src = rule.loop
        for value in source_values(src, env_of()):
            if evaluate(rule.when, env_of().bind(var, value)):
                self.run(rule.effects, env_of, cur, pre, draws, None, {var: value})
                return True
        return False

    # ------------------------------------------------------------ observation, outcome

    def channel_probs(self, c: ir.Channel, env, oracle=None) -> list[float]:
        """Probability of each value index of a channel (the extra last: no answer)."""
        n = len(c.values)
        if c.distribution is not None and c.expr is None:
            probs = [0.0] * n
            for value, p in c.distribution:
                probs[c.values.index(int(value.value))] += probability(p, env)
        else:
            true = self._value_index(c, int(evaluate(c.expr, env)))
            probs = [1.0 if i == true else 0.0 for i in range(n)]
            if c.accuracy is not None:
                probs = noisy(true, n, probability(c.accuracy, env))
            if oracle is not None and oracle.reliability is not None:
                probs = noisy(true, n, probability(oracle.reliability, env))
        if c.availability is not None:
            q = probability(c.availability, env)
            probs = [p * q for p in probs] + [1.0 - q]
        return probs

    @staticmethod
    def _value_index(c: ir.Channel, value: int) -> int:
        if value not in c.values:
            raise ModelFault(f"observation '{c.name}' = {value} is outside its values "
                             f"{c.values[0]}..{c.values[-1]}", c.span)
        return c.values.index(value)

    def channel_index(self, c: ir.Channel, env, draws, oracle=None) -> int:
        """The observed value index: availability, then the value, as separate draws."""
        if c.availability is not None:
            q = probability(c.availability, env)
            if draws.choose([q, 1.0 - q]) == 1:
                return len(c.values)
            c = replace(c, availability=None)
        probs = self.channel_probs(c, env, oracle)
        if not is_noisy(c, oracle):
            return probs.index(1.0)                   # a plain channel makes no draw
        return draws.choose(probs)

    def channels_of(self, schema):
        """The schema's own channels (a shared signature holds another schema's)."""
        if schema.oracle is not None:
            return (oracle_channel(schema.oracle, self.task),)
        return schema.observe if schema.observe is not None else self.task.observe

    def observe(self, schema, action, cur, pre, draws) -> int:
        sig = self.alphabet.signature_of(schema.name)
        env = self.bind_args(self.env(cur, pre), action)
        return sig.encode([self.channel_index(c, env, draws, schema.oracle)
                           for c in self.channels_of(schema)])

    def obs_likelihood(self, s, a: int, s_next, o: int) -> float:
        action = self.task.ground_actions[a]
        schema = self.task.actions[action.schema]
        sig = self.alphabet.signature_of(schema.name)
        if not sig.offset <= o < sig.offset + sig.size:
            return 0.0
        env = self.bind_args(self.env(s_next, s), action)
        prob = 1.0
        for c, i in zip(self.channels_of(schema), sig.decode(o)):
            prob *= self.channel_probs(c, env, schema.oracle)[i]
        return prob

    def sample_initial(self, u) -> list[int]:
        """One state from the initial belief, one uniform number per slot."""
        lay = self.layout
        s = [0] * lay.size
        for slot, (obj, prop) in enumerate(lay.slots):
            prior = self.task.objects[obj].priors[prop]
            s[slot] = prior[pick([p for _, p in prior], float(u[slot]))][0]
        s[lay.questions] = self.task.questions
        return s

    def outcome(self, schema, action, cur, pre) -> tuple[float, int]:
        env = self.bind_args(self.env(cur, pre), action)
        reward = 0.0
        if schema.reward is not None:
            reward += float(evaluate(schema.reward, env))
        if schema.cost is not None:
            reward -= float(evaluate(schema.cost, env))
        if self.task.reward_step is not None:
            reward += float(evaluate(self.task.reward_step, env))
        if any(evaluate(r, env) for r in self.task.risk):
            return reward + self.task.reward_risk, RISK
        if self.task.goal is not None and evaluate(self.task.goal, env):
            return reward + self.task.reward_goal, GOAL
        if self.task.horizon is not None and cur[self.layout.t] >= self.task.horizon:
            return reward, HORIZON
        return reward, RUNNING


__all__ = ["Interpreter", "ModelFault", "StepResult", "bindings", "pick"]
