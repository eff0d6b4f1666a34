"""The one registry of diagnostic codes, banded by pipeline stage.

Bands
- E0xxx / W0xxx  driver: usage, I/O (files that cannot be read or written)
- E1xxx / W1xxx  preprocessor (#include, #define, #if, #error, #pragma)
- E2xxx / W2xxx  lexer and parser (syntax)
- E3xxx / W3xxx  semantic analysis (names, types, uniform/varying, outputs)
- E4xxx / W4xxx  lowering and OSL back end (unsupported constructs, lights, OSL compile)
- E5xxx / W5xxx  reference evaluator (runtime faults)

Every message's wording lives here (as naga keeps its in one mapping): a stage reports
``CODE`` and the format arguments, never free text. ``tests/test_diagnostics.py``
checks that every code is unique and triggered by at least one test.
"""

from __future__ import annotations

from ..records import record


@record(frozen=True)
class Code:
    code: str
    template: str
    help: str | None = None

    @property
    def is_error(self) -> bool:
        return self.code.startswith("E")


_CODES: list[Code] = [
    # --- driver --------------------------------------------------------------------------
    Code("E0001", "cannot read '{path}': {reason}"),
    Code("E0002", "cannot write '{path}': {reason}"),
    Code("E0003", "{message}"),  # usage error, argparse's own wording
    Code("E0004", "the input has no shader definition", "a .sl file needs a `surface`, "
         "`light`, `displacement`, `volume`, `imager` or `class` definition to translate"),
    Code("E0005", "cannot read light rig '{path}': {reason}"),
    Code("E0006", "'{path}' is nested too deeply to translate (the recursion limit was "
         "reached)", "split deeply nested statements or expressions into smaller pieces"),
    Code("E0007", "too many errors emitted, stopping now ({count} more not shown)",
         "--max-errors N shows up to N errors (0: all)"),
    Code("E0008", "out of memory", "the input needs more memory than this process may use "
         "(see `ulimit -v`)"),
    Code("W0001", "{count} more warning(s) not shown",
         "--max-errors N shows up to N errors and N warnings (0: all)"),
    Code("E0009", "'{shader}' is a shader of type {kind}; {command} needs {expected}"),
    Code("E0010", "the shader needs the coordinate system '{space}', but scene '{scene}' "
         "has no object named '{space}' and the light rig no [coordsys.{space}]",
         "add an object (an Empty) named '{space}' to the scene, or the rig entry "
         "(docs/compat.md, \"Named coordinate systems\")"),
    # --- preprocessor ----------------------------------------------------------------------
    Code("E1001", "include file '{name}' not found", "searched: {searched}"),
    Code("E1002", "#include cycle: '{name}' includes itself through {chain}"),
    Code("E1003", "malformed #include: expected \"file\" or <file>"),
    Code("E1004", "unknown preprocessor directive '#{name}'"),
    Code("E1005", "#{directive} without a matching #if"),
    Code("E1006", "unterminated #{directive}: no matching #endif"),
    Code("E1007", "#error {message}"),
    Code("E1008", "malformed #define: {reason}"),
    Code("E1009", "macro '{name}' expects {expected} argument(s), got {got}"),
    Code("E1010", "unterminated argument list in use of macro '{name}'"),
    Code("E1011", "cannot evaluate #{directive} expression: {reason}"),
    Code("E1012", "malformed #line: {reason}"),
    Code("E1013", "#include nested too deeply (more than {depth} levels)"),
    Code("W1001", "#pragma ignored: '{text}'"),
    Code("W1002", "macro '{name}' redefined", "the previous definition is replaced"),
    Code("E1014", "cannot read include file '{name}': {reason}"),
    Code("E1015", "#{directive} after #else"),
    Code("E1016", "expansion of macro '{name}' is too large or nested too deeply"),
    Code("E1017", "#{directive} expects a macro name"),
    Code("W1003", "#warning {message}"),
    # --- lexer / parser --------------------------------------------------------------------
    Code("E2001", "unexpected character '{char}'"),
    Code("E2002", "unterminated string literal", "close the string with `\"` on the same line"),
    Code("E2003", "unterminated block comment", "close the comment with `*/`"),
    Code("E2004", "malformed number '{text}'"),
    Code("E2005", "expected {expected}, found {found}"),
    Code("E2006", "expected an expression, found {found}"),
    Code("E2007", "expected a type, found {found}"),
    Code("E2008", "unknown shader type '{name}'",
         "shader types are surface, displacement, light, volume, imager, transformation"),
    Code("E2009", "invalid assignment target"),
    Code("E2010", "'{word}' is a reserved word and cannot be used as a name"),
    Code("E2011", "array size must be a positive integer constant"),
    Code("E2012", "break/continue level must be a positive integer constant"),
    Code("E2013", "invalid character in string escape '\\{char}'"),
    # leniencies (docs/compat.md): constructs RenderMan's compilers accepted
    Code("W2001", "C-style float suffix in '{text}' ignored: the number is {value}"),
    Code("W2002", "'{word}' is a shader-type keyword; it is taken as a variable name here"),
    Code("W2003", "stray ';' in a parameter list ignored"),
    Code("E2014", "statements or expressions nested too deeply (more than {limit} levels)",
         "split the expression (a long sum into partial sums) or the statement into smaller "
         "pieces"),
    Code("E2015", "array size {size} is over the limit of {limit} elements"),
    # --- semantic analysis ----------------------------------------------------------------
    Code("E3001", "use of undeclared identifier '{name}'"),
    Code("E3002", "'{name}' is already declared in this scope"),
    Code("E3003", "unknown function '{name}'"),
    Code("E3004", "no overload of '{name}' takes ({args})", "candidates: {candidates}"),
    Code("E3005", "cannot convert {src} to {dst}"),
    Code("E3006", "operator '{op}' cannot be applied to {left} and {right}"),
    Code("E3007", "operator '{op}' cannot be applied to {operand}"),
    Code("E3008", "'{name}' is only available inside {where}"),
    Code("E3009", "a varying value cannot be assigned to uniform '{name}'",
         "declare '{name}' varying, or make the value uniform"),
    Code("E3010", "'{name}' is not assignable"),
    Code("E3011", "return outside a function"),
    Code("E3012", "function '{name}' must return {type}"),
    Code("E3013", "'{what}' used outside a loop"),
    Code("E3014", "break/continue level {level} exceeds the {depth} enclosing loop(s)"),
    Code("E3015", "condition must be a float (or comparison), found {type}"),
    Code("E3016", "argument {index} of '{name}' is an output and needs an assignable "
         "variable"),
    Code("E3017", "cannot index {type}"),
    Code("E3018", "'{type}' has no component or member '{member}'"),
    Code("E3019", "'{name}' is not a function"),
    Code("E3020", "unknown space '{space}' for {type}", "known spaces: {known}"),
    Code("E3021", "{construct} is only allowed in {where}"),
    Code("E3022", "array '{name}' initialiser has {got} element(s); {expected} expected"),
    Code("E3023", "wrong number of components: {type} takes {expected}, got {got}"),
    Code("E3024", "the type of '{name}' cannot be {type}"),
    Code("E3025", "extern '{name}' is declared {declared}, but the variable is {actual}",
         "declare it `extern {actual} {name};`"),
    Code("E3030", "getshader() needs a constant string: co-shaders are resolved when the "
         "shader is translated", "name the co-shader's handle as a literal, "
         "getshader(\"name\")"),
    Code("E3031", "co-shader '{name}' ('{path}') has no class to run", "a co-shader is an "
         "RSL 2.0 class: `class {name}(params) {{ members; public methods }}`"),
    Code("E3032", "the co-shaders present disagree on the type of '{name}': {types}",
         "give the method or member one type in every co-shader"),
    Code("E3033", "{name}() needs a constant string name: co-shaders are resolved when "
         "the shader is translated", "name the member or method as a literal, "
         "{name}(h, \"name\")"),
    Code("E3034", "getlights() takes no arguments or \"category\" and a constant string",
         "write getlights() or getlights(\"category\", \"name\"): lights are resolved "
         "when the shader is translated"),
    Code("E3035", "co-shader '{name}' fetches a co-shader that leads back to it: {chain}",
         "a co-shader's getshader() may name the other co-shaders, but not itself or one "
         "that fetches it (its methods would call themselves, which OSL cannot compile)"),
    Code("W3001", "function '{func}' reads the global '{name}' without declaring it extern",
         "add `extern {type} {name};` to the function body"),
    Code("W3003", "the result of '{name}' is not used"),
    # leniencies (docs/compat.md): translated with the meaning RenderMan's compilers gave
    Code("W3004", "uniform '{name}' receives a varying value here; it is made varying",
         "declare '{name}' varying to say so"),
    Code("W3005", "cast from {src} to {dst}: the components are copied unchanged"),
    Code("W3006", "'{name}' on a {type}: the {type}'s components are used as a colour's"),
    Code("W3007", "'{name}' with colour arguments is applied component by component"),
    Code("W3008", "assigning 'L' outside illuminate or solar has no effect (the light has no "
         "direction there): the value is evaluated and dropped"),
    Code("W3009", "'L' assigned inside {where}: the assigned direction is what surfaces see"),
    Code("W3011", "space 'eye' is taken as 'camera' (the same space in PRMan and BMRT)"),
    Code("W3015", "the named coordinate system '{space}' is not in the light rig: it must "
         "be an object of that name in the Blender scene when rendering",
         "or add [coordsys.{space}] to the rig (--lights): docs/compat.md"),
    Code("W3016", "'{space}' is not a standard space: it is taken as a named coordinate "
         "system", "did you mean '{suggestion}'? (a named space is a Blender object or a "
         "rig [coordsys.{space}] entry when rendering: docs/compat.md)"),
    Code("W3012", "local '{name}' hides the shader parameter of the same name from here on"),
    Code("W3013", "array '{name}' initialiser has {got} values; the {extra} past its size "
         "{expected} are dropped"),
    Code("W3014", "the literal {text} is outside float32's range: Cycles computes in float32, "
         "where it is {what}", "the reference evaluator (float64) keeps it: the two will "
         "differ wherever it matters"),
    # --- lowering / OSL back end ------------------------------------------------------------
    Code("E4001", "{construct} is not supported in {mode} mode", "{hint}"),
    Code("E4002", "the light rig has no light that '{shader}' can place: {reason}"),
    Code("E4003", "internal error: the generated OSL failed to compile (this is a bug in "
         "rsl_bridge, please report it)", "{message}"),
    Code("E4004", "light shader '{name}' not found", "searched: {searched}"),
    Code("E4005", "malformed light rig: {reason}"),
    Code("W4001", "{construct} cannot become a Cycles closure here; it falls back to exact "
         "mode", "{hint}"),
    Code("E4006", "recursive call to '{name}' cannot be inlined into OSL"),
    Code("E4007", "texture '{name}' cannot be used: {reason}",
         "tried: {tried}; texture search path: {search}"),
    Code("W4004", "the {method}() method of class '{cls}' is not run",
         "this {kind} runs {order}, in that order (a class without a surface() "
         "method runs opacity(), prelighting(), lighting() and postlighting())"),
    Code("W4005", "light '{light}': '{shader}' does not fit a Blender {kind} light; it "
         "is lit as {used}", "'{shader}' fits these light types: {fits}"),
    Code("W4003", "physical mode drops {dropped} of light '{light}'",
         "Cycles lights the closures with its own lamp; exact mode runs the RSL light"),
    Code("W4002", "{function}(\"{name}\") into a {type} has no answer in Cycles: it "
         "returns 0 and leaves the output unchanged", "rsl_bridge/messages.py lists the "
         "answered queries"),
    Code("W4013", "{function}(\"{name}\") has no answer: {reason}; it returns 0 and "
         "leaves the output unchanged"),
    Code("E4016", "{function}() needs the parameter's name as a string literal: messages "
         "between shaders are answered when the shader is translated"),
    Code("E4017", "cannot run the displacement shader before '{shader}': {reason}"),
    Code("E4018", "the atmosphere '{shader}' has no Cycles volume in physical mode: "
         "{reason}", "physical mode maps the exponential fog, a marched extinction "
         "(ir/fogmap.py) and a blend affine in Ci (ir/affine.py); use --mode exact for "
         "any other volume shader"),
    Code("E4019", "the interior '{shader}' has no Cycles volume in physical mode: "
         "{reason}", "physical mode maps an exponential fog or a marched extinction to "
         "the material's Volume (ir/fogmap.py); use --mode exact, where opposite() still "
         "reads the interior's parameters"),
    Code("E4020", "the interior and the atmosphere are both '{shader}': their parameters "
         "would be the same sockets ({shader}_*)", "give one of them a copy under "
         "another shader name"),
    Code("W4018", "the interior '{shader}' is not rendered in exact mode: exact mode shades "
         "the surface an eye ray hits, and trace() sees the colours of what it hits, not "
         "media; opposite() reads its parameters", "--mode physical renders it as the "
         "material's Volume (a closed mesh whose surface lets rays in)"),
    Code("W4014", "light '{light}': a {kind} lamp would shape the RSL light a second time; "
         "its RSL shader drives the emission of a Point light only",
         "make it a Point light: the RSL code has its own cone and falloff"),
    Code("W4011", "co-shader '{name}' is not present: getshader() gives null",
         "co-shaders present: {present} (name one with --coshader NAME=FILE.sl or the "
         "rig's [coshaders])"),
    Code("W4012", "no co-shader or rig light present has a {what} '{name}': this access "
         "gives 0 (it runs only through a null handle)", "co-shaders present: {present}"),
    Code("E4008", "cannot apply the atmosphere to '{shader}': {reason}"),
    Code("W4009", "area light '{light}': exact mode samples its {shape} as the rectangle "
         "of the same area", "make it a SQUARE or RECTANGLE light to sample its own shape"),
    Code("W4010", "light '{light}': '{shader}' reads P, the points of an area light's own "
         "geometry; a rig light has none (P is 0) and it is not sampled",
         "use the arealight standard light, or give the shader a 'float __sample' and "
         "'float samples' parameter and place its points from them (docs/design.md, "
         "\"Area lights\")"),
    Code("E4009", "gather() category {category} is not supported",
         "\"illuminance\" (rays against the scene) is the category translated"),
    Code("E4010", "gather() output '{name}' needs a {expected} variable, not {type}"),
    Code("W4006", "physical mode keeps {construct} as in exact mode: {reason}"),
    Code("W4007", "{function}() option '{option}' is ignored in Cycles",
         "the ray count is the samples argument and the self-intersection distance is "
         "fixed (docs/design.md, \"Ray tracing\")"),
    Code("W4008", "gather() output '{name}' has no answer in Cycles: the variable is left "
         "unchanged", "answered: {answered}"),
    Code("E4013", "texture '{name}' is a cube-face environment map ({path}): Cycles' "
         "OSL environment() reads lat-long maps only",
         "make a lat-long map of its six faces: rsl-bridge maketx --envcube PX NX PY NY PZ "
         "NZ -o map.tx (docs/design.md, \"Textures\")"),
    Code("W4021", "textureinfo(\"{name}\") into a {type} has no answer: it returns 0 and "
         "leaves the output unchanged", "the queries: {queries} (rsl_bridge/messages.py)"),
    Code("W4022", "textureinfo(..., \"type\") of a texture name computed at run time: "
         "it returns 0 unless the name is one the shader holds as a constant",
         "Cycles' OSL cannot pass the string answer to the shader, so \"type\" is read "
         "when translating, for those names (rsl_bridge/texinfo.py)"),
    # --- reference evaluator ---------------------------------------------------------------
    Code("E5002", "{construct} is not supported by the reference evaluator"),
    Code("W5001", "division by zero (the result is 0, as RenderMan renderers give)"),
    Code("W5002", "domain error in '{name}' (argument clamped into its domain)"),
    Code("E5003", "a loop did not end after {count} iterations",
         "the reference evaluator stops runaway loops; check the loop's condition and step"),
    Code("W5003", "index {index} out of range for '{name}' of length {length} (clamped, "
         "as OSL does)"),
    Code("W5004", "unknown coordinate system: {space} (the identity is used)"),
    Code("W5007", "{call}() on resizable array '{name}' beyond its bound of {bound} "
         "elements (dropped, as the OSL translation drops it)"),
    Code("W5005", "shadows of light '{light}' are not computed: the scene gives no geometry "
         "to trace against"),
    Code("W5006", "texture '{name}' cannot be read: the fill colour magenta is used"),
    Code("W5008", "texture '{name}' has {channels} channel(s): channel {channel} is not one "
         "of them; the fill colour magenta is used"),
]

REGISTRY: dict[str, Code] = {}
for _c in _CODES:
    if _c.code in REGISTRY:  # pragma: no cover - guarded by a test
        raise RuntimeError(f"duplicate diagnostic code {_c.code}")
    REGISTRY[_c.code] = _c


def lookup(code: str) -> Code:
    return REGISTRY[code]
