% spacearm verify: runs the user's tau = f(q, qd, qdd) for spacearm_pin/verify/octave_model.py.
% Started once per model (octave --no-gui --quiet --norc --no-history this_file), then for each
% request: reads the states from WORK/states.bin (float64, N rows of q, qd, qdd, row-major) and
% answers on the reply pipe, the torques (N x nv float64, row-major) following the line "ok". Environment: SPACEARM_FN (function name),
% SPACEARM_DIR (its folder), SPACEARM_NV, SPACEARM_WORK, SPACEARM_REPLY (the reply pipe).
% Requests are the file WORK/request (its content: the number of states), renamed into place by
% Python; Octave's reads of a pipe wait for a full buffer, so requests are files, polled.
% Replies, one line each: "ready", "ok batch|loop" (then the torques), "error <message on one line>".
1;

function spacearm_say(reply, text)
  fprintf(reply, "%s\n", regexprep(strtrim(text), '\s+', ' '));
  fflush(reply);
end

function X = spacearm_read(name, n, nv)
  fid = fopen(name, 'r');
  X = fread(fid, [3 * nv, n], 'double')';
  fclose(fid);
end

function [T, mode, problem] = spacearm_run(fn, Q, QD, QDD, nv, mode)
  n = size(Q, 1);
  T = [];
  problem = '';
  if ~strcmp(mode, 'loop')
    ok = false;
    try
      T = feval(fn, Q, QD, QDD);
      ok = isnumeric(T) && isequal(size(T), [n, nv]);
      if ok && strcmp(mode, 'unknown') && n > 1
        % a per-state function may return n x nv by accident: compare rows with one-row calls
        for i = unique([1, ceil(n / 2), n])
          t = feval(fn, Q(i, :), QD(i, :), QDD(i, :));
          if ~isnumeric(t) || numel(t) ~= nv || any(abs(t(:)' - T(i, :)) > 1e-9 * max(1, abs(T(i, :))))
            ok = false;
            break;
          end
        end
      end
    catch
      ok = false;
    end
    if ok
      mode = 'batch';
    elseif strcmp(mode, 'batch')
      problem = sprintf('returned size %s on a batch of %d states, expected %d x %d', mat2str(size(T)), n, n, nv);
      return;
    else
      mode = 'loop';
    end
  end
  if strcmp(mode, 'loop')
    T = zeros(n, nv);
    for i = 1:n
      try
        t = feval(fn, Q(i, :)', QD(i, :)', QDD(i, :)');
      catch err
        problem = sprintf('%s at state %d', err.message, i);
        return;
      end
      if ~isnumeric(t) || numel(t) ~= nv
        problem = sprintf('returned %s of size %s at state %d, expected %d numbers', class(t), mat2str(size(t)), i, nv);
        return;
      end
      T(i, :) = double(t(:)');
    end
  end
  if ~isreal(T)
    problem = 'returned complex values, expected real numbers';
  end
end

reply = fopen(getenv('SPACEARM_REPLY'), 'w');
fn = getenv('SPACEARM_FN');
nv = str2double(getenv('SPACEARM_NV'));
work = getenv('SPACEARM_WORK');
addpath(getenv('SPACEARM_DIR'));
try
  count = nargin(fn);
catch err
  if ~isempty(strfind(err.message, 'script'))
    spacearm_say(reply, ['error is a script, not a function: expected a function file "function tau = ' fn '(q, qd, qdd)"']);
  else
    spacearm_say(reply, ['error ' err.message]);
  end
  exit(0);
end
if count >= 0 && count < 3
  spacearm_say(reply, sprintf('error %s takes %d arguments, expected tau = %s(q, qd, qdd)', fn, count, fn));
  exit(0);
end
spacearm_say(reply, 'ready');
mode = 'unknown';
request = fullfile(work, 'request');
states = fullfile(work, 'states.bin');
idle = 0;
while true
  if exist(request, 'file')
    text = fileread(request);
    delete(request);
    if strcmp(strtrim(text), 'quit')
      break;
    end
    n = str2double(text);
    X = spacearm_read(states, n, nv);
    [T, mode, problem] = spacearm_run(fn, X(:, 1:nv), X(:, nv + 1:2 * nv), X(:, 2 * nv + 1:3 * nv), nv, mode);
    if isempty(problem)
      fprintf(reply, "ok %s\n", mode);
      fwrite(reply, double(T)', 'double');
      fflush(reply);
    else
      spacearm_say(reply, ['error ' problem]);
    end
    idle = 0;
  else
    % requests come in bursts (the harness's checks): poll fast just after one, slower when idle
    if idle < 500
      pause(0.0001);
    elseif idle < 10000
      pause(0.001);
    else
      pause(0.01);
    end
    idle = idle + 1;
    if mod(idle, 500) == 0
      % a heartbeat: fails (and ends Octave) once Python is gone
      fprintf(reply, "\n");
      fflush(reply);
    end
  end
end
