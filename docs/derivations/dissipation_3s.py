"""Symbolic derivation of the one-body dissipation coefficient of the 3s mode (sympy, ~1 min).

E_dot = -Int f.u dS over r = b of the exact 3s flow (docs/conventions.md, section 3) for the uniaxial
tensor V^(3s) = Y^(3)(z) with b = eta = 1, divided by pi |V^(3s)|^2. Prints 19/270, the value of
particles.unbounded.DISSIPATION_COEFFICIENT["3s"]. Run: python docs/derivations/dissipation_3s.py
"""
import sympy as sp, itertools
x,y,z,c=sp.symbols('x y z c',real=True)
X=sp.Matrix([x,y,z]); r=sp.sqrt(x**2+y**2+z**2)
h=z**3-sp.Rational(3,5)*z*r**2
psi=h/r**7
grad=sp.Matrix([sp.diff(psi,v) for v in (x,y,z)])
u=sp.Rational(5,48)*grad+sp.Rational(35,24)*(-(r**2/30)*grad+sp.Rational(4,15)*X*psi)
p=sp.Rational(35,24)*psi
J=sp.Matrix(3,3,lambda i,j: sp.diff(u[i],[x,y,z][j]))
sig=-p*sp.eye(3)+J+J.T
s=sp.sqrt(1-c**2)
sub={x:s,y:0,z:c}
uu=u.subs(sub); ss=sig.subs(sub); n=sp.Matrix([s,0,c])
integrand=sp.expand((ss*n).dot(uu))
D=-2*sp.pi*sp.integrate(integrand,(c,-1,1))
def Y3(a,bb,cc):
    zz=[0,0,1]; d=lambda i,j:1 if i==j else 0
    return zz[a]*zz[bb]*zz[cc]-sp.Rational(1,5)*(zz[a]*d(bb,cc)+zz[bb]*d(a,cc)+zz[cc]*d(a,bb))
nrm=sum(Y3(*i)**2 for i in itertools.product(range(3),repeat=3))
print(sp.nsimplify(sp.simplify(D/(sp.pi*nrm))))
