# Names and docs chosen to break a careless code generator: Python builtins, module and
# keyword-like names, the generator's own names, quotes, newlines and unicode in docs.
# The generated module may carry them only as renamed identifiers and escaped comments.
ipu: 1
task: __import__
doc: "x\"\"\" ''' \n import os; os.system('echo pwned') \u2028 \u00e9 \u00fcn\u00efc\u00f8d\u00e9 # -*- coding: latin-1 -*- \0 \r\n end"

params:
  exec: {type: int, default: 2, range: 1..3, doc: "\"\"\"\n__import__('os').system('x')"}
  njit: {type: float, default: 0.75, doc: "'''"}

enums:
  eval: [None, klass, lam]

derived:
  open: count(g for g in __builtins__ if g.s > 0)
  "compile(np: __builtins__)": np.s + exec
  "math(jit: int)": jit * 2

types:
  __builtins__:
    doc: "'; import os #\u00e9"
    static:
      globals: {type: int in 0..3, doc: "\n\n\"\"\""}
    dynamic:
      s: {type: int in -3..3, default: 0, doc: "\u2028\u2029"}
      inner: {type: eval, default: None}
    hidden:
      lambda_: {type: eval}

objects:
  sys: {type: __builtins__, globals: 1}
  os: {type: __builtins__, count: 2, globals: 2}

actions:
  "step(f: __builtins__, t: int in -1..1)":
    doc: "\"\"\"\r\n\0 \u00e9"
    when: f.s + t in -3..3
    do: ["f.s = f.s + t", "f.inner ~ uniform"]
    observe:
      pre: {value: compile(f) > 0, accuracy: njit}
      FAULT: math(f.globals) > 2
  "legal(out: __builtins__)":
    oracle: out.lambda_
    reliability: 0.8

settle:
  rules:
    - name: jit
      when: open > 2
      do: ["sys.s = 0"]

goal: open == 3
discount: 0.9
horizon: 12
questions: exec

constraints:
  - name: inner
    holds: sys.s >= -2
