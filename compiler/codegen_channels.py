"""Observation channels: drawing an action's observation symbol in step, its probability
in obs_likelihood, and the channel values an `after` property reads from a symbol. The
symbols are mixed-radix codes of the channels' value indices (observations.Signature).
"""

from __future__ import annotations

from . import ir
from .codegen_facts import Scope
from .codegen_text import indent, literal, pick_chain, var_name
from .errors import CheckError
from .interpret import is_noisy
from .observations import oracle_channel


class ChannelCode:
    """Observations of the task being compiled; needs ExpressionCode, StaticFacts, Emitter."""

    def channels_of(self, schema: ir.ActionSchema):
        """The schema's own channels, numbered as its signature in the alphabet.

        Schemas may share a signature (same channel names and values, or questions
        about one property); the signature's channels are then another schema's, whose
        expressions read that schema's variables, so each schema uses its own."""
        sig = self.alphabet.signature_of(schema.name)
        if schema.oracle is not None:
            own = (oracle_channel(schema.oracle, self.task),)
        else:
            own = schema.observe if schema.observe is not None else self.task.observe
        shape = tuple((len(c.values) + (c.availability is not None), c.values) for c in own)
        if shape != tuple((r, c.values) for r, c in zip(sig.radices, sig.channels)):
            raise CheckError(f"the observations of {schema.name} do not fit the symbols "
                             f"it shares with other actions ({sig.key})", schema.span,
                             "give actions that share observation symbols the same "
                             "channels, values and availability")
        return own

    def true_index(self, c: ir.Channel, sc: Scope) -> str:
        lo, n = c.values[0], len(c.values)
        value = self.x(c.expr, sc)
        if c.values != tuple(range(lo, lo + n)):
            raise CheckError(f"observation '{c.name}' has gaps in its values", c.span)
        if self.within(c.expr, lo, lo + n - 1, sc):
            if c.expr.ty.kind == "bool":
                return f"np.int64({value})"
            return value if lo == 0 else f"({value} - {literal(lo)})"
        fid = self.fault(f"observation '{c.name}' has a value outside its alphabet", c.span)
        return f"{self.use('vindex')}({value}, {literal(lo)}, {n}, f, {fid})"

    def channel_draw(self, c: ir.Channel, k: int, oracle, sc: Scope) -> list[str]:
        """Lines setting `i{k}`, the observed value index (n: no answer), as interpret.py."""
        n = len(c.values)
        if c.distribution is not None and c.expr is None:
            probs = [f"p{k}_{j} = {self.x_prob(p, sc)}" for j, (_, p) in
                     enumerate(c.distribution)]
            value = probs + self._weights(c, k) + ["x = u[iu]", "iu += 1"]
            value += pick_chain([f"w{k}_{i}" for i in range(n)], f"c{k}",
                                 [[f"i{k} = {i}"] for i in range(n)])
        else:
            value = [f"r{k} = {self.true_index(c, sc)}"] + self._accuracy(c, k, oracle, sc)
            if is_noisy(c, oracle):
                value += ["x = u[iu]", "iu += 1",
                          f"i{k} = {self.use('pick_noisy')}(r{k}, {n}, a{k}, x)"]
            else:
                value.append(f"i{k} = r{k}")
        if c.availability is None:
            return value
        # Availability is its own draw, made first: pick([q, 1 - q]) gives 0 iff x < q.
        return [f"q{k} = {self.x_prob(c.availability, sc)}", "x = u[iu]", "iu += 1",
                f"if x < q{k}:"] + indent(value) + ["else:", f"    i{k} = {n}"]

    def _weights(self, c: ir.Channel, k: int) -> list[str]:
        """Per value index, the sum of its distribution entries (0.0 + p + ...)."""
        terms = {i: ["0.0"] for i in range(len(c.values))}
        for j, (value, _) in enumerate(c.distribution):
            terms[c.values.index(int(value.value))].append(f"p{k}_{j}")
        return [f"w{k}_{i} = {' + '.join(parts)}" for i, parts in terms.items()]

    def _accuracy(self, c, k, oracle, sc) -> list[str]:
        if not is_noisy(c, oracle):
            return []                           # e.g. accuracy 1: nothing is drawn
        lines = []
        if c.accuracy is not None:
            lines.append(f"a{k} = {self.x_prob(c.accuracy, sc)}")
        if oracle is not None and oracle.reliability is not None:
            lines.append(f"a{k} = {self.x_prob(oracle.reliability, sc)}")
        if not lines:
            lines.append(f"a{k} = 1.0")          # a draw over one-hot probabilities
        return lines

    def channel_likelihood(self, c: ir.Channel, k: int, oracle, sc: Scope) -> list[str]:
        """Lines setting `w{k}`, the probability of value index `i{k}`."""
        n = len(c.values)
        if c.distribution is not None and c.expr is None:
            lines = [f"p{k}_{j} = {self.x_prob(p, sc)}" for j, (_, p) in
                     enumerate(c.distribution)]
            lines.append(f"w{k} = 0.0")
            for j, (value, _) in enumerate(c.distribution):
                lines += [f"if i{k} == {c.values.index(int(value.value))}:",
                          f"    w{k} += p{k}_{j}"]
        else:
            lines = [f"r{k} = {self.true_index(c, sc)}"] + self._accuracy(c, k, oracle, sc)
            if is_noisy(c, oracle):
                lines.append(f"w{k} = {self.use('lik_noisy')}(r{k}, {n}, a{k}, i{k})")
            else:
                lines.append(f"w{k} = 1.0 if i{k} == r{k} else 0.0")
        if c.availability is not None:
            lines += [f"q{k} = {self.x_prob(c.availability, sc)}",
                      f"if i{k} == {n}:", f"    w{k} = 1.0 - q{k}",
                      "else:", f"    w{k} = w{k} * q{k}"]
        return lines

    def observe_lines(self, schema, sc: Scope) -> list[str]:
        sig = self.alphabet.signature_of(schema.name)
        lines = []
        chans = self.channels_of(schema)
        for k, c in enumerate(chans):
            lines.append(f"# observe {self.where(c.span, c.name)}")
            lines += self.channel_draw(c, k, schema.oracle, sc)
        code = "0"
        for k, r in enumerate(sig.radices):
            code = f"i{k}" if k == 0 else f"({code}) * {r} + i{k}"
        return lines + [f"obs = {sig.offset} + {code}" if chans else f"obs = {sig.offset}"]

    def likelihood_lines(self, schema) -> list[str]:
        """P(code | ...) of one schema's signature, inline in obs_likelihood (a function
        per schema would cost numba compile time for a few lines)."""
        sig = self.alphabet.signature_of(schema.name)
        sc = self.params_scope(schema)
        chans = self.channels_of(schema)
        lines = [f"code = o - {sig.offset}"]
        for k in reversed(range(len(chans))):       # as Signature.decode
            lines += [f"i{k} = code % {sig.radices[k]}", f"code = code // {sig.radices[k]}"]
        lines.append("prob = 1.0")
        for k, c in enumerate(chans):
            lines.append(f"# {self.where(c.span, c.name)}")
            lines += self.channel_likelihood(c, k, schema.oracle, sc)
            lines.append(f"prob *= w{k}")
        return lines + ["return prob"]

    def bind_observed(self, prop, schema) -> list[str]:
        """Lines binding an `after` property's channel variables to the values that the
        observation o encodes (mixed radix, last channel fastest); a channel that gave
        no answer makes the property hold."""
        if not any(v is not None for v in prop.observed):
            return []
        sig = self.alphabet.signature_of(schema.name)
        lines = [f"code = o - {sig.offset}"]
        for var, chan, radix in reversed(list(zip(prop.observed, sig.channels, sig.radices))):
            lines.append(f"i = code % {radix}")
            lines.append(f"code = code // {radix}")
            if var is None:
                continue
            lines += [f"if i >= {len(chan.values)}:", "    return True",
                      f"{var_name(var)} = {_values_lookup(chan)}[i]"]
        return lines


def channel_exprs(c: ir.Channel, oracle):
    """Every expression a channel evaluates (whether its likelihood may fault)."""
    out = [c.expr, c.accuracy, c.availability] + [p for _, p in c.distribution or ()]
    if oracle is not None:
        out.append(oracle.reliability)
    return [e for e in out if e is not None]


def _values_lookup(chan) -> str:
    """A channel's values as a literal tuple (bools as bools)."""
    if chan.ty.kind == "bool":
        return "(" + ", ".join("True" if v else "False" for v in chan.values) + ",)"
    return "(" + ", ".join(str(int(v)) for v in chan.values) + ",)"


__all__ = ["ChannelCode", "channel_exprs"]
