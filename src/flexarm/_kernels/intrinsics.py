"""Operations numba has no name for, emitted as LLVM intrinsics."""
from llvmlite import ir
from numba import types
from numba.core.extending import intrinsic


@intrinsic
def fma(typingctx, a, b, c):
    """a b + c rounded once (llvm.fma: the hardware's fused multiply-add, or libm's exact one without it)."""
    if not all(isinstance(v, types.Float) for v in (a, b, c)):
        return None

    def codegen(context, builder, signature, args):
        d = args[0].type
        f = builder.module.declare_intrinsic("llvm.fma", [d], ir.FunctionType(d, [d, d, d]))
        return builder.call(f, args)

    return types.float64(types.float64, types.float64, types.float64), codegen
