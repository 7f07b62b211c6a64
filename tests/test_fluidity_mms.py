"""Manufactured solutions for the cylindrical fluidity operators.

The exact fields are smooth functions of r chosen to satisfy the boundary
conditions; the source that makes them exact is derived symbolically by UFL
from the very expressions the solver uses for mu(r), 1/xi^2 and g_loc.
Observed L2 rates must be degree + 1.
"""
import numpy as np
import pytest
import ufl

from rheo import laws as law
from rheo.fe import domain, fluidity
from rheo.fe.backend import dolfinx

R_IN, R_OUT, D, RHO, P = 16.44e-3, 23.21e-3, 0.44e-3, 1050.0, 2000.0
H = R_OUT - R_IN
MU_I = 0.33
COOP = {"mu_s": 0.26, "b": 1.38, "A": 0.401, "mu_I": "linear"}
GE = {"mu_s": 0.26, "b": 0.956, "nu_l": 0.243, "I_in": 0.3, "I_out": 0.1}


def exact(R, bc, scale):
    s = (R - R_IN) / H
    return scale * (ufl.sin(np.pi * s) if bc == "zero" else ufl.cos(np.pi * s) + 2.0)


def exact_ge(R):
    """I = 0.1 (cos(pi s) + 2) >= I_loc everywhere: the reaction term
    I - I mu/mu(I) is monotone there, so the manufactured solution is the
    unique one.  (Below I_loc it is not: the algebraic part has two roots and
    Newton may pick the other, which is a property of the model.)"""
    return exact(R, "zero_flux", 0.1)


def cylindrical_laplacian(u, R):
    return ufl.div(R * ufl.grad(u)) / R


def l2_error(problem, u_exact):
    dx = ufl.Measure("dx", domain=problem.domain.mesh, metadata={"quadrature_degree": 12})
    form = dolfinx.fem.form(problem.domain.R * (problem.u - u_exact) ** 2 * dx)
    return np.sqrt(dolfinx.fem.assemble_scalar(form))


def observed_rates(model, params, degree, bc):
    errors = []
    cells = [8, 16, 32, 64]
    for n in cells:
        dom = domain.radial(R_IN, R_OUT, n)
        mu = law.stress_ratio_couette(dom.R, R_IN, MU_I)
        if model == "cooperative":
            def source(R):
                g = exact(R, bc, 100.0)
                k = law.inv_xi_squared(mu, params["mu_s"], params["A"], D)
                return -cylindrical_laplacian(g, R) + k * (g - law.g_local(mu, P, RHO, D, params))
        else:
            def source(R):
                i = exact_ge(R)
                return (-params["nu_l"] * D**2 * cylindrical_laplacian(i, R)
                        + i - i * mu / law.mu_linear(i, params["mu_s"], params["b"]))
        prob = fluidity.FluidityProblem(dom, model, {**params, "fluidity_bc": bc}, d=D, rho_s=RHO,
                                        p=P, degree=degree, source=source)
        prob.solve(MU_I)
        u_exact = exact(dom.R, bc, 100.0) if model == "cooperative" else exact_ge(dom.R)
        errors.append(l2_error(prob, u_exact))
    errors = np.array(errors)
    return np.log2(errors[:-1] / errors[1:]), errors


@pytest.mark.parametrize("degree", [1, 2, 3])
@pytest.mark.parametrize("bc", ["zero", "zero_flux"])
def test_cooperative_rates(degree, bc):
    rates, errors = observed_rates("cooperative", COOP, degree, bc)
    assert abs(rates[-1] - (degree + 1)) < 0.15, (rates, errors)


@pytest.mark.parametrize("degree", [1, 2])
@pytest.mark.parametrize("bc", ["zero", "zero_flux"])   # "zero": I = I_in, I_out at the walls
def test_gradient_expansion_rates(degree, bc):
    rates, errors = observed_rates("gradient_expansion", GE, degree, bc)
    assert abs(rates[-1] - (degree + 1)) < 0.15, (rates, errors)
