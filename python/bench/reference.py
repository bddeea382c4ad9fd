"""The authors' DaD (docs/method.md, "DaD, the authors' algorithm") written here in plain NumPy, as the reference the benchmark times
`dad.fit` against and the tests check it with. Written from the description, not from
their code: ridge regression of Δ = x_{t+1} − x_t on the raw [x_t, u_t] with an
unpenalised intercept (scikit-learn's `Ridge(alpha=1e-4)`, solved by Cholesky on the
centred normal equations as scikit-learn does for dense data), the offset multi-step error,
the power and error filters, and the first strict minimum of the validation error over
refits 0 … N − 1. `SklearnRidge` is the same fit by scikit-learn itself (`dad(...,
learner=SklearnRidge)`), for a user's usual way of writing this job.
"""

import numpy as np


class Ridge:
    """x̂' = x + [x, u] W + b."""

    def __init__(self, inputs, targets, alpha):
        mean_in, mean_out = inputs.mean(axis=0), targets.mean(axis=0)
        zc, yc = inputs - mean_in, targets - mean_out
        gram = zc.T @ zc + alpha * np.eye(zc.shape[1])
        self.w = np.linalg.solve(gram, zc.T @ yc)
        self.b = mean_out - mean_in @ self.w

    def predict(self, x, u):
        return x + np.concatenate([x, u], axis=-1) @ self.w + self.b


class SklearnRidge:
    """x̂' = x + sklearn.linear_model.Ridge(alpha).predict([x, u]) (scikit-learn imported on
    first use: an optional dependency, `pip install "./python[bench]"`)."""

    def __init__(self, inputs, targets, alpha):
        from sklearn.linear_model import Ridge as ScikitRidge  # noqa: PLC0415

        self.model = ScikitRidge(alpha=alpha).fit(inputs, targets)

    def predict(self, x, u):
        return x + self.model.predict(np.concatenate([x, u], axis=-1))


def rollouts(model, states, controls):
    """x̂ (K, T + 1, n) from every trajectory's x_0 under its controls, all K at once."""
    out = np.empty_like(states)
    out[:, 0] = states[:, 0]
    for t in range(controls.shape[1]):
        out[:, t + 1] = model.predict(out[:, t], controls[:, t])
    return out


def offset_error(model, states, controls, predicted=None):
    """Mean over trajectories of sqrt(mean_k ‖x̂_k − x_{k+1}‖²), k = 0 … T − 1."""
    p = rollouts(model, states, controls) if predicted is None else predicted
    d = p[:, :-1] - states[:, 1:]
    return float(np.mean(np.sqrt(np.mean(np.sum(d * d, axis=2), axis=1))))


def pairs(states, controls):
    inputs = np.concatenate([states[:, :-1], controls], axis=2).reshape(-1, states.shape[2] + controls.shape[2])
    targets = (states[:, 1:] - states[:, :-1]).reshape(-1, states.shape[2])
    return inputs, targets


def dad(train, validation, iterations=25, alpha=1e-4, power_filter=1.0, error_filter=1.5, learner=Ridge):
    """The authors' DaD on (states (K, T + 1, n), controls (K, T, m)) pairs of arrays, with
    `learner(inputs, targets, alpha)` as the fit (`Ridge` or `SklearnRidge`).

    Returns (selected iteration, validation errors of refits 0 … N − 1, kept pairs per
    iteration 1 … N, the selected model)."""
    xs, us = train
    inputs, targets = pairs(xs, us)
    model = learner(inputs, targets, alpha)
    power = float(np.mean(np.sqrt(np.mean(np.sum(xs * xs, axis=2), axis=1))))
    models, errors, kept = [model], [], []
    for _ in range(iterations):
        errors.append(offset_error(model, *validation))
        predicted = rollouts(model, xs, us)
        threshold = error_filter * offset_error(model, xs, us, predicted)
        # Synthetic pairs [x̂_t, u_t] -> x_{t+1} − x̂_t, t = 0 … T − 1.
        corr = xs[:, 1:] - predicted[:, :-1]
        norm = np.sqrt(np.sum(corr * corr, axis=2))
        keep = (norm < power_filter * power) & (norm < threshold)
        new_in = np.concatenate([predicted[:, :-1], us], axis=2)[keep]
        inputs = np.concatenate([inputs, new_in])
        targets = np.concatenate([targets, corr[keep]])
        kept.append(int(keep.sum()))
        model = learner(inputs, targets, alpha)
        models.append(model)
    best = 0
    for i, e in enumerate(errors):
        if e < errors[best]:
            best = i
    return best, errors, kept, models[best]
