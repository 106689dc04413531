"""What the command groups share (``forceguide``, ``forceguide sim``, ``forceguide ros``): the
user errors -- one message on stderr naming the problem, exit status 2, no traceback -- and the
--config option."""
from __future__ import annotations

import functools

import click

from forceguide.config import ConfigError

__all__ = ["CONFIG_OPTION", "InputError", "user_errors"]

CONFIG_OPTION = click.option("--config", "config_path", type=click.Path(dir_okay=False),
                             default=None, help="TOML file over the defaults (table 4.2).")


class InputError(click.ClickException):
    """A user error: message on stderr, exit status 2."""

    exit_code = 2


def user_errors(command):
    """Turn the errors a user can cause into InputError (no traceback)."""

    @functools.wraps(command)
    def wrapper(*args, **kwargs):
        from forceguide.extras import MissingExtra, missing_extra_for
        from forceguide.replay import ReplayError

        try:
            return command(*args, **kwargs)
        except (ConfigError, ReplayError, MissingExtra) as exc:
            raise InputError(str(exc)) from exc
        except ImportError as exc:  # a module of an optional extra, imported where it is needed
            missing = missing_extra_for(exc, click.get_current_context().command_path)
            if missing is None:
                raise
            raise InputError(str(missing)) from exc
        except OSError as exc:
            name = f" {exc.filename}" if exc.filename else ""
            raise InputError(f"cannot access{name}: {exc.strerror or exc}") from exc

    return wrapper
